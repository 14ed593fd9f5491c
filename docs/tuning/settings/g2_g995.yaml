flat: {gamma: 0.995, q_init: -200.0}
