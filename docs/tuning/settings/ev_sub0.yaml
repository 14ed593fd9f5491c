tactician: {end_value: strategist, subgoal_reward: 0.0}
