strategist:
  use_ranges: false
  landmark_cell: 2.5
  landmark_cells: 6
  q_init: -100.0
tactician: {bounce_subgoal: false}
