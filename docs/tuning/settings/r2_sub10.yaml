tactician: {bounce_subgoal: false, subgoal_reward: 10.0}
strategist: {q_init: -100.0, alpha: 0.3}
