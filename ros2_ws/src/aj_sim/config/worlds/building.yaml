# Default world: a 25 x 25 m building interior (paper Section IV.A; its Figure 7 is not
# available, so this layout is our own). Walls are 0.2 m thick, doors 2 m wide.
#
#   y 25 +-----------+-----------+-----------+
#        |  A start  |     B     |     C     |      top row: three rooms, no doors between
#        |  (2,22.5) |           |           |      them; each opens onto the corridor
#   y 15 +----  -----+-----  ----+-----  ----+
#        |        corridor   (R)             |      R: recharge point (12.5, 13), r = 1 m
#   y 11 +-  -------+---  -------------------+
#        |    D     |     E       |    F     |      bottom row: D and E open onto the corridor,
#        |          |             |    +-----+      F only through E (door high in x = 16)
#        |                        |     G    |      G: goal room in the lower-right corner,
#        |          |             |   [goal] |      door in its left wall (y 3.5-5.5)
#   y  0 +----------+-------------+----+-----+
#       x 0         8             16  19.5   25
#
# Shortest route: A -> corridor -> E -> F -> G. A uniformly random agent needs thousands of
# primitive actions (measure: python -m aj_sim.bench random --world building).
name: building
description: >-
  Six rooms and a corridor; start upper left (room A), goal in room G in the lower-right
  corner, reachable only through the corridor, room E and room F; recharge in the corridor.
size: [25.0, 25.0]
walls:
  # Corridor wall, top (y = 15): doors of room A (x 6-8), room B (11.5-13.5), room C (19-21)
  - [0, 14.9, 6, 15.1]
  - [8, 14.9, 11.5, 15.1]
  - [13.5, 14.9, 19, 15.1]
  - [21, 14.9, 25, 15.1]
  # Corridor wall, bottom (y = 11): doors of room D (x 2-4) and room E (10-12); F has none
  - [0, 10.9, 2, 11.1]
  - [4, 10.9, 10, 11.1]
  - [12, 10.9, 25, 11.1]
  # A | B (x = 8.5) and B | C (x = 16.5), no doors
  - [8.4, 15.1, 8.6, 25]
  - [16.4, 15.1, 16.6, 25]
  # D | E (x = 8): door y 3-5
  - [7.9, 0, 8.1, 3]
  - [7.9, 5, 8.1, 10.9]
  # E | F (x = 16): door y 8-10
  - [15.9, 0, 16.1, 8]
  - [15.9, 10, 16.1, 10.9]
  # Goal room G in the corner of F: top wall (y = 6), left wall (x = 19.5) with a door y 3.5-5.5
  - [19.4, 5.9, 25, 6.1]
  - [19.4, 0, 19.6, 3.5]
  - [19.4, 5.5, 19.6, 5.9]
start: [2.0, 22.5]
goal: [22.5, 0.5, 24.5, 2.5]
recharge:
  position: [12.5, 13.0]
  radius: 1.0
