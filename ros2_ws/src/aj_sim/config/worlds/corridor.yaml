# Two halves joined by one door at the ceiling (learning family): the first strategy of the
# route leads away from the goal.
#
#   y 25 +---------------  --------------+     door: x 12.4-12.6 wall, y 23-25, at the ceiling
#        | start (2, 22.5) |             |
#        |                 |             |
#        |                 |      [goal] |
#   y  0 +-----------------+-------------+
#       x 0               12.5          25
#
# Shortest wall-to-wall route: Up (to the ceiling), Right (through the door to the right
# wall), Down (to the floor, in the goal corner).
# Random agent (aj world stats corridor --trials 10): 498 ± 25 primitive actions per
# episode, 0.1358 collisions per action.
name: corridor
description: >-
  A wall from the floor to 2 m below the ceiling at x = 12.5 splits the interior; the start
  is on the left, the goal in the lower-right corner, and the only way across is at the top.
size: [25.0, 25.0]
walls:
  - [12.4, 0, 12.6, 23]
start: [2.0, 22.5]
goal: [22.5, 0.5, 24.5, 2.5]
recharge:
  position: [6.0, 12.5]
  radius: 1.0
