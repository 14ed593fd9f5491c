tactician: {bounce_subgoal: false}
strategist: {q_init: -100.0, alpha: 0.5}
