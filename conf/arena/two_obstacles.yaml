# The corridor of `empty` with two blocks, one on each wall, staggered: the robot
# must weave (first pass above the lower block, then below the upper one).
name: two_obstacles
goal_x: 1.0
rects:
  - [-0.2, -0.2, 12.2, 0.0]
  - [-0.2, 4.0, 12.2, 4.2]
  - [-0.2, 0.0, 0.0, 4.0]
  - [12.0, 0.0, 12.2, 4.0]
  - [7.4, 0.0, 8.2, 2.2]      # on the lower wall
  - [3.6, 1.8, 4.4, 4.0]      # on the upper wall
starts:
  - [10.9037, 2.0, 3.141592653589793]
  - [10.9037, 2.0, 3.391592653589793]
  - [10.9037, 2.0, 2.891592653589793]
  - [10.9037, 2.0, 3.641592653589793]
  - [10.9037, 2.0, 2.641592653589793]
