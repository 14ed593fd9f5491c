# An open interior with a walled-off goal room in the lower-right corner (learning family).
#
#   y 25 +-------------------------------+
#        | start (2, 22.5)               |
#        |                               |
#   y  8 |                 +-------------+     goal room: x 17-25, y 0-8
#        |                 |      [goal] |     door: its left wall, y 0-2, at the floor
#   y  0 +-----------------  ------------+
#       x 0               17            25
#
# Shortest wall-to-wall route: Down (to the floor), Right (along the floor through the door
# into the goal).
# Random agent (aj world stats goal_room --trials 10): 548 ± 41 primitive actions per
# episode, 0.1166 collisions per action.
name: goal_room
description: >-
  An open interior with a goal room in the lower-right corner whose only door is in its left
  wall at the floor; start upper left.
size: [25.0, 25.0]
walls:
  - [16.9, 7.9, 25, 8.1]
  - [16.9, 2, 17.1, 7.9]
start: [2.0, 22.5]
goal: [22.5, 0.5, 24.5, 2.5]
recharge:
  position: [8.0, 12.5]
  radius: 1.0
