# Two walls across the interior with doors at opposite ends (learning family).
#
#   y 25 +-------------------------------+
#        | start (2, 22.5)               |
#   y 17 +---------------------------+   +     upper door: x 23-25, against the right wall
#        |                               |
#   y  8.5 +   +---------------------------+     lower door: x 0-2, against the left wall
#        |                        [goal] |
#   y  0 +-------------------------------+
#       x 0  2                      23  25
#
# Shortest wall-to-wall route: Right, Down (through the upper door onto the lower wall), Left,
# Down (through the lower door to the floor), Right (along the floor into the goal).
# Random agent (aj world stats switchback --trials 10): 924 ± 37 primitive actions per
# episode, 0.1640 collisions per action.
name: switchback
description: >-
  Two walls across the interior, the upper with a 2 m door against the right wall, the lower
  with one against the left wall; start upper left, goal in the lower-right corner.
size: [25.0, 25.0]
walls:
  - [0, 16.9, 23, 17.1]
  - [2, 8.4, 25, 8.6]
start: [2.0, 22.5]
goal: [22.5, 0.5, 24.5, 2.5]
recharge:
  position: [12.5, 12.75]
  radius: 1.0
