# Flat SARSA's defaults of the learning family (docs/learning.md, rounds 1-5), before round 6
# (the calibrated world and the family together). The flat settings files of rounds 1-2 are
# relative to these: to rerun one, merge it over this file. The hierarchy of those rounds is
# ros2_ws/src/aj_agent/config/no_end_value.yaml.
flat: {alpha: 0.2, gamma: 0.99, q_init: -100.0, range_thresholds: [1.0, 2.5],
       velocity_magnitudes: [0.3, 0.9]}
