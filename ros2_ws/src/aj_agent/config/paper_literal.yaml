# Agent settings (aj run / aj experiment --agent-config FILE): the learners' node parameters.
# The first reading of the paper: every Q table starts at 0, the tactician sees the world frame
# (4 ranges, vx, vy) and a strategy ends only at a full stop (speed < 0.3 m/s) near its wall.
# These were the defaults until the measurements in the README's design notes ("Learning: what
# the tables start from and see") replaced them.
flat:
  q_init: 0.0
tactician:
  frame: world
  stationary_along: false
  q_init: 0.0
