tactician: {q_init: -15.0}
strategist: {q_init: -100.0}
