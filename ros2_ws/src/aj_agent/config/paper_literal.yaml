# Agent settings (aj run / aj experiment --agent-config FILE): the learners' node parameters.
# The first reading of the paper: every Q table starts at 0, the tactician sees the world frame
# (4 ranges, vx, vy), a strategy ends only at a full stop (speed < 0.3 m/s) near its wall, even
# in an interval with a bounce, and learns within itself only (Algorithm 2); alpha and gamma as
# first chosen. These were the defaults until the measurements in docs/design-notes.md
# ("Learning") replaced them.
flat:
  q_init: 0.0
  gamma: 0.95
tactician:
  frame: world
  stationary_along: false
  bounce_subgoal: true
  end_value: none
  q_init: 0.0
  gamma: 0.98
strategist:
  q_init: 0.0
  alpha: 0.2
