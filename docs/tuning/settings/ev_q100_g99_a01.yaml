tactician: {end_value: strategist, q_init: -100.0, gamma: 0.99, alpha: 0.1}
