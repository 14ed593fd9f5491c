tactician: {end_value: strategist, q_init: -300.0, gamma: 0.99}
