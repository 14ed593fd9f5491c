# Round 5: a fourth strategist range edge at 14 m (the sensors see 20 m in a 25 m world), the
# defaults otherwise.
tactician: {bounce_subgoal: false}
strategist: {q_init: -100.0, alpha: 0.3, range_thresholds: [1.5, 4.0, 8.0, 14.0]}
