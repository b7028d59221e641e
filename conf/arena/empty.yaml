# A walled corridor 12 m long and 4 m wide; the goal line is x = 1 (left).
# Starts near x = 11 facing the goal (pi) turned by 0, +-0.25, +-0.5 rad: the robot
# must learn to keep off the side walls.
name: empty
goal_x: 1.0
rects:
  - [-0.2, -0.2, 12.2, 0.0]   # bottom wall
  - [-0.2, 4.0, 12.2, 4.2]    # top wall
  - [-0.2, 0.0, 0.0, 4.0]     # left wall (behind the goal line)
  - [12.0, 0.0, 12.2, 4.0]    # right wall (behind the starts)
starts:
  - [10.9037, 2.0, 3.141592653589793]
  - [10.9037, 2.0, 3.391592653589793]
  - [10.9037, 2.0, 2.891592653589793]
  - [10.9037, 2.0, 3.641592653589793]
  - [10.9037, 2.0, 2.641592653589793]
