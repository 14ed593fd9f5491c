tactician: {subgoal_reward: 10.0}
strategist: {q_init: -100.0}
