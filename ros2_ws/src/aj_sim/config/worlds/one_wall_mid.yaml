# One wall across the 25 x 25 m interior with one 2 m door in its middle (a held-out check of
# the learning family: no wall meets the door, so no strategy can line up with it).
#
#   y 25 +-------------------------------+
#        | start (2, 22.5)               |
#   y 12.5 +-------------+   +-------------+     door: x 11.5-13.5, mid-wall
#        |                               |
#        |                        [goal] |     goal: lower-right corner
#   y  0 +-------------------------------+
#       x 0          11.5  13.5           25
#
# No wall-to-wall route passes the door: a Down strategy passes it only when the UAV happens to
# be above it.
# Random agent (aj world stats one_wall_mid --trials 10): 649 ± 12 primitive actions per
# episode, 0.1377 collisions per action.
name: one_wall_mid
description: >-
  One wall across the interior at y = 12.5 with a 2 m door in its middle; start upper left,
  goal in the lower-right corner.
size: [25.0, 25.0]
walls:
  - [0, 12.4, 11.5, 12.6]
  - [13.5, 12.4, 25, 12.6]
start: [2.0, 22.5]
goal: [22.5, 0.5, 24.5, 2.5]
recharge:
  position: [12.5, 18.0]
  radius: 1.0
