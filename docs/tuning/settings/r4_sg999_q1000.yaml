# Round 4: gamma 0.999 with its table from -1 / (1 - gamma) = -1000.
tactician: {bounce_subgoal: false}
strategist: {q_init: -1000.0, alpha: 0.3, gamma: 0.999}
root: {gamma: 0.999}
