tactician: {end_value: strategist}
