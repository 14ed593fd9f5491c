tactician: {q_init: -15.0}
