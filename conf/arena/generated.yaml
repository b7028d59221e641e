# A world drawn from a seed (sim/generate.py): the paper's corridor (12 x 4 m inside 0.2 m
# walls, goal line x <= 1, the five starts) with `obstacles` blocks, each on a wall or
# standing free, checked solvable from every start for the robot's disc plus `margin`.
#   python -m embedrl arena=generated arena.seed=3 arena.obstacles=3
#   python -m embedrl.render arena=generated arena.seed=3
#   python -m embedrl arena=generated arena.per_generation=4   # a distribution of worlds
name: ${world_name:${.obstacles},${.seed},${.per_generation}}   # folders: one a seed
folder: ${.name}
seed: 0
obstacles: 2
frame: [12.0, 4.0]            # width, height of the free space (m)
wall: 0.2
goal_x: 1.0
zone: [2.5, 9.5]              # blocks lie within x_min..x_max
block_width: [0.6, 1.2]       # x extent (m)
block_length: [1.0, 2.4]      # y extent (m): how far a wall block reaches out
free_share: 0.4               # chance a block stands free instead of on a wall
margin: 0.05                  # clearance beyond the robot's radius the path check asks for
per_generation: 0             # k > 0: train in k worlds drawn afresh each generation
starts:
  - [10.9037, 2.0, 3.141592653589793]
  - [10.9037, 2.0, 3.391592653589793]
  - [10.9037, 2.0, 2.891592653589793]
  - [10.9037, 2.0, 3.641592653589793]
  - [10.9037, 2.0, 2.641592653589793]
