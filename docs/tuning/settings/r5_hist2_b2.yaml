# Round 5: the last two strategies with two range edges (1.5, 6 m): about as many states as
# the defaults' 1,536 x 2, fewer to learn than r5_hist2's.
tactician: {bounce_subgoal: false}
strategist: {q_init: -100.0, alpha: 0.3, history: 2, range_thresholds: [1.5, 6.0]}
