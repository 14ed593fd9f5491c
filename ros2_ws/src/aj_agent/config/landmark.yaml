# Agent settings (aj run / aj experiment --agent-config FILE): the learners' node parameters.
# The strategist's state is the bearing of the recharge point (the landmark the paper's agent
# tracks for its battery, Section IV.B) in 2.5 m cells instead of the coarse ranges, with a
# pessimistic start. It tells the rooms of the building apart, which the ranges cannot. It
# scores best on the learning family (with the tactician of round 6 and of round 7) but is not
# the default, as it gives the strategist a position that the paper's agents and flat SARSA do
# not have (docs/learning.md, with its measurements in the building).
strategist:
  use_ranges: false
  landmark_cell: 2.5
  landmark_cells: 6
  q_init: -100.0
