# Calibrated world (issue 15): a 25 x 25 m building interior whose random agent comes near the
# paper's (Section V.A: 3,278 primitive actions per episode, 0.1456 collisions per action).
# Layout n2_w5_g1 of the search in docs/worlds.md, chosen by the rule stated there before any
# layout was measured. Walls 0.2 m thick, doors 2 m wide, every door against a wall that meets
# it at a corner. It carries its own physics: linear drag 0.198 1/s (3 m/s is the terminal
# speed of the paper's 0.25 N on 0.42 kg); other worlds keep the SimConfig defaults.
#
#   y 25 +--------------+--------------+
#        |   A start    |      B       |     upper row: two rooms, no door between them;
#        |   (2, 22.5)  |              |     A's door in its right corner (x 10.4-12.4),
#   y 16 +-----------  -+-  -----------+     B's in its left corner (x 12.6-14.6)
#        |        corridor   (R)       |     R: recharge point (12.5, 13.5), r = 1 m
#   y 11 +  ------------+------------  +     lower row: C's door in its left corner (x 0-2),
#        |      C       |      D       |     D's in its right corner (x 23-25)
#        |              |       +------+ y 6 G: goal room in D's lower-right corner
#        |              |       |  G   |     (x 19.5-25, y 0-6), its door at the floor in
#        |              |         goal |     its left wall (y 0-2)
#   y  0 +--------------+--------------+
#       x 0            12.5    19.5    25
#
# Shortest wall-to-wall route: Right (to the A | B wall), Down (A's door, across the corridor),
# Right (to the corridor's end), Down (D's door, onto G's roof), Left (to D's left wall), Down,
# Right (G's door, along the floor into the goal).
# Random agent (aj world stats calibrated --trials 10 --max-steps 100000; the file's drag):
# 3414 ± 271 primitive actions per episode, 0.1387 ± 0.0004 collisions per action, no
# episode at the cap (the paper: 3278 and 0.1456). At the default step cap of 10,000
# (aj world stats calibrated --trials 10): 3270 ± 202 and 0.1388 ± 0.0005, 4.9 % of the
# episodes cut at the cap.
name: calibrated
description: >-
  Two rooms above a 5 m corridor and two below it; start upper left (room A), goal in room G
  in the lower-right corner, reached through the corridor and room D; every door against a
  room corner; recharge in the corridor; drag 0.198 1/s (the random agent's figures near the
  paper's).
physics:
  drag: 0.198
size: [25.0, 25.0]
walls:
  # Corridor wall, top (y = 16): doors of room A (x 10.4-12.4) and B (12.6-14.6)
  - [0.0, 15.9, 10.4, 16.1]
  - [14.6, 15.9, 25.0, 16.1]
  # Corridor wall, bottom (y = 11): doors of room C (x 0-2) and D (23-25)
  - [2.0, 10.9, 23.0, 11.1]
  # A | B and C | D (x = 12.5), no doors
  - [12.4, 15.9, 12.6, 25.0]
  - [12.4, 0.0, 12.6, 10.9]
  # Goal room G in the corner of D: top wall (y = 6), left wall (x = 19.5) with a door at the
  # floor (y 0-2)
  - [19.4, 5.9, 25.0, 6.1]
  - [19.4, 2.0, 19.6, 5.9]
start: [2.0, 22.5]
goal: [22.5, 0.5, 24.5, 2.5]
recharge:
  position: [12.5, 13.5]
  radius: 1.0
