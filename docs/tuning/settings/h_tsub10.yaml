tactician: {subgoal_reward: 10.0}
