strategist: {q_init: -100.0}
