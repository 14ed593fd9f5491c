# Agent settings (aj run / aj experiment --agent-config FILE): the learners' node parameters.
# The strategist's state is the bearing of the recharge point (the landmark the paper's agent
# tracks for its battery, Section IV.B) in 2.5 m cells instead of the coarse ranges, with a
# pessimistic start. It tells the rooms of the building apart, which the ranges cannot: the
# hierarchy then halves its steps in the building within 150 episodes (docs/design-notes.md, "Learning").
strategist:
  use_ranges: false
  landmark_cell: 2.5
  landmark_cells: 6
  q_init: -100.0
