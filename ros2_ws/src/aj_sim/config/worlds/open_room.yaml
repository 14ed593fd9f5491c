# One empty 10 x 10 m room: a short task for tests and quick demos.
# Ranges at the start (2, 8) with the default body half-width 0.2 m: up 1.8, right 7.8,
# down 7.8, left 1.8 m.
name: open_room
description: One empty 10 x 10 m room; start upper left, goal lower right, recharge centre.
size: [10.0, 10.0]
walls: []
start: [2.0, 8.0]
goal: [7.5, 0.5, 9.5, 2.5]
recharge:
  position: [5.0, 5.0]
  radius: 0.75
