# Default world: a 25 x 25 m building interior (paper Section IV.A; its Figure 7 is not
# available, so this layout is our own). Walls are 0.2 m thick, doors 2 m wide.
#
#   y 25 +-----------+-----------+-----------+
#        |  A start  |     B     |     C     |      top row: three rooms, no doors between
#        |  (2,22.5) |           |           |      them; each opens onto the corridor
#   y 15 +-------  --+--  -------+--  -------+      (A's door in its right corner, B's and
#        |        corridor   (R)             |       C's in their left corners)
#   y 11 +  --------+-----------  +------    +      R: recharge point (12.5, 13), r = 1 m
#        |    D     |     E       |    F     |      bottom row: D opens in its left corner, E
#        |          |             |          |      in its right corner, F in its right corner
#        |          |             |   +------+      G: goal room in the lower-right corner,
#        |          |             |    [goal]|      door in its left wall, at the floor
#   y  0 +----------+-------------+----------+
#       x 0         8             16         25
#
# Every door sits against a wall that meets it at a corner (A's against A's right wall, the
# corridor's doors against the walls below them), so a UAV that moves wall to wall (the HAM
# strategies of Section IV.B stop "stationary near a wall") can line up with each door. The
# shortest wall-to-wall route is Right, Down (A's door, across the corridor), Right (to the
# corridor's end), Down (F's door, onto G's roof), Left (to F's left wall), Down, Right (G's
# door, along the floor into the goal). What it costs a uniformly random agent:
# `aj world stats building` (figures: docs/design-notes.md, "Map").
name: building
description: >-
  Six rooms and a corridor; start upper left (room A), goal in room G in the lower-right
  corner, reached through the corridor and room F; every door against a room corner;
  recharge in the corridor.
size: [25.0, 25.0]
walls:
  # Corridor wall, top (y = 15): doors of room A (x 6.4-8.4), B (8.6-10.6), C (16.6-18.6)
  - [0, 14.9, 6.4, 15.1]
  - [10.6, 14.9, 16.6, 15.1]
  - [18.6, 14.9, 25, 15.1]
  # Corridor wall, bottom (y = 11): doors of room D (x 0-2), E (13.9-15.9), F (23-25)
  - [2, 10.9, 13.9, 11.1]
  - [15.9, 10.9, 23, 11.1]
  # A | B (x = 8.5) and B | C (x = 16.5), no doors
  - [8.4, 14.9, 8.6, 25]
  - [16.4, 14.9, 16.6, 25]
  # D | E (x = 8) and E | F (x = 16), no doors
  - [7.9, 0, 8.1, 10.9]
  - [15.9, 0, 16.1, 10.9]
  # Goal room G in the corner of F: top wall (y = 6), left wall (x = 19.5) with a door at the
  # floor (y 0-2)
  - [19.4, 5.9, 25, 6.1]
  - [19.4, 2, 19.6, 5.9]
start: [2.0, 22.5]
goal: [22.5, 0.5, 24.5, 2.5]
recharge:
  position: [12.5, 13.0]
  radius: 1.0
