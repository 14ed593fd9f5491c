tactician: {bounce_subgoal: false}
strategist: {q_init: -200.0, alpha: 0.3}
