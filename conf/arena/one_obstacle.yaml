# The corridor of `empty` with one block in the middle, passable on either side
# (gaps of 1.4 m for a robot 0.6 m wide).
name: one_obstacle
goal_x: 1.0
rects:
  - [-0.2, -0.2, 12.2, 0.0]
  - [-0.2, 4.0, 12.2, 4.2]
  - [-0.2, 0.0, 0.0, 4.0]
  - [12.0, 0.0, 12.2, 4.0]
  - [5.5, 1.4, 6.5, 2.6]      # the obstacle
starts:
  - [10.9037, 2.0, 3.141592653589793]
  - [10.9037, 2.0, 3.391592653589793]
  - [10.9037, 2.0, 2.891592653589793]
  - [10.9037, 2.0, 3.641592653589793]
  - [10.9037, 2.0, 2.641592653589793]
