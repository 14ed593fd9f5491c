flat: {gamma: 0.99, q_init: -50.0}
