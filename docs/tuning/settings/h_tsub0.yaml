tactician: {subgoal_reward: 0.0}
