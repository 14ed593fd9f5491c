# The winners of `aj tune flat` and `aj tune hrl` in the calibrated world (issue 17): each
# learner's best mean return of the last 30 of 150 episodes over tuning seeds 1-5, 16 settings
# each (docs/learning.md, "Round 6"). The flat section is also flat SARSA's default; the
# hierarchy's are not: over the learning family and the calibrated world together its defaults
# score better (the same page). shrl and shrl-battery read the hierarchy's sections. The tune
# ran before round 7: its tactician learns within a strategy only (end_value: none).
flat: {q_init: -100.0, alpha: 0.1, gamma: 0.995, range_thresholds: [1.0, 2.5],
       velocity_magnitudes: [0.3, 1.2]}
tactician: {end_value: none, q_init: 0.0, alpha: 0.3, gamma: 0.95, frame: strategy,
            stationary_along: true, step_cap: 40, subgoal_reward: 0.0}
strategist: {q_init: 0.0, alpha: 0.2, range_thresholds: [2.0, 6.0], history: 2}
