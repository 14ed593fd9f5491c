# One open 25 x 25 m hall: the default building without its inner walls (same start, goal in
# the lower-right corner, recharge point). A memoryless policy on the range bins can reach the
# goal here ("fly right, then down"), so it is where the learners' learning shows plainly.
# What it costs a uniformly random agent: `aj world stats hall` (figures: docs/design-notes.md,
# "Map").
name: hall
description: >-
  An open 25 x 25 m hall without inner walls; start upper left, goal in the lower-right
  corner, recharge in the middle.
size: [25.0, 25.0]
walls: []
start: [2.0, 22.5]
goal: [22.5, 0.5, 24.5, 2.5]
recharge:
  position: [12.5, 13.0]
  radius: 1.0
