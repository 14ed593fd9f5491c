# H1_independent with the strategist's table from -100 (as the defaults), round 4.
tactician: {frame: world, stationary_along: false, step_cap: 40, subgoal_reward: 0.0,
            q_init: -30.0, alpha: 0.2, gamma: 0.98}
strategist: {range_thresholds: [1.0, 2.5], alpha: 0.2, gamma: 0.99, q_init: -100.0}
