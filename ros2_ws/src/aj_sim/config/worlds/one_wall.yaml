# One wall across the 25 x 25 m interior with one 2 m door at its right end (learning family).
#
#   y 25 +-------------------------------+
#        | start (2, 22.5)               |
#   y 12.5 +---------------------------+   +     door: x 23-25, against the right wall
#        |                               |
#        |                        [goal] |     goal: lower-right corner
#   y  0 +-------------------------------+
#       x 0                     23      25
#
# Shortest wall-to-wall route: Right (to the right wall), Down (through the door to the floor,
# in the goal corner).
# Random agent (aj world stats one_wall --trials 10): 419 ± 15 primitive actions per
# episode, 0.1362 collisions per action.
name: one_wall
description: >-
  One wall across the interior at y = 12.5 with a 2 m door against the right wall; start
  upper left, goal in the lower-right corner.
size: [25.0, 25.0]
walls:
  - [0, 12.4, 23, 12.6]
start: [2.0, 22.5]
goal: [22.5, 0.5, 24.5, 2.5]
recharge:
  position: [12.5, 18.0]
  radius: 1.0
