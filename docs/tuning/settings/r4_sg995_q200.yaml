# Round 4: gamma 0.995 (200 ticks) with its table from -200.
tactician: {bounce_subgoal: false}
strategist: {q_init: -200.0, alpha: 0.3, gamma: 0.995}
root: {gamma: 0.995}
