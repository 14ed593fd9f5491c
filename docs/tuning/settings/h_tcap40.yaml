tactician: {step_cap: 40}
