flat: {q_init: 0.0}
