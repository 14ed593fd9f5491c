tactician: {bounce_subgoal: false, alpha: 0.2}
strategist: {q_init: -100.0, alpha: 0.3}
