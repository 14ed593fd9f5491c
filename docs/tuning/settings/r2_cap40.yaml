tactician: {bounce_subgoal: false, step_cap: 40}
strategist: {q_init: -100.0, alpha: 0.3}
