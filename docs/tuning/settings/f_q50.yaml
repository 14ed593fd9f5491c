flat: {q_init: -50.0}
