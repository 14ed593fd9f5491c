# The defaults before the learning family (docs/design-notes.md, "Learning"), written out against
# today's defaults.
flat: {alpha: 0.2, gamma: 0.95, q_init: -20.0, range_thresholds: [1.0, 2.5],
       velocity_magnitudes: [0.3, 0.9]}
tactician: {bounce_subgoal: true, end_value: none, q_init: -30.0, gamma: 0.98}
strategist: {alpha: 0.2, q_init: 0.0}
