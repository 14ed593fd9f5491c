flat: {gamma: 0.98, q_init: -50.0}
