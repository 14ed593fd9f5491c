# Round 4: the strategist with a longer horizon (gamma 0.999, 1,000 ticks; the root equal).
tactician: {bounce_subgoal: false}
strategist: {q_init: -100.0, alpha: 0.3, gamma: 0.999}
root: {gamma: 0.999}
