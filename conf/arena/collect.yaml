# The collection arena (paper Fig. 6): an 18 x 18 m field with walls and blocks of
# many sizes, so that the wandering robot's readings cover many situations.
# rects: [x_min, y_min, x_max, y_max] in metres; starts: [x, y, heading (rad)].
name: collect
goal_x: 0.5          # unused for collection; kept so every arena has the same keys
rects:
  # outer walls
  - [-0.2, -0.2, 18.2, 0.0]
  - [-0.2, 18.0, 18.2, 18.2]
  - [-0.2, 0.0, 0.0, 18.0]
  - [18.0, 0.0, 18.2, 18.0]
  # thin walls
  - [3.0, 2.0, 3.1, 6.0]
  - [6.0, 3.0, 10.0, 3.1]
  - [13.0, 1.5, 13.1, 5.5]
  - [2.0, 9.0, 5.5, 9.1]
  # squares
  - [7.0, 6.0, 8.0, 7.0]
  - [11.0, 8.0, 11.5, 8.5]
  - [15.0, 7.0, 16.5, 8.5]
  - [5.0, 13.0, 5.6, 13.6]
  # long bars
  - [9.0, 11.0, 15.0, 11.4]
  - [1.5, 15.5, 8.0, 15.8]
  # a corner (L shape)
  - [12.0, 14.0, 16.0, 14.3]
  - [15.7, 14.3, 16.0, 16.5]
  # a narrow gap between two blocks
  - [7.5, 9.5, 8.4, 10.5]
  - [9.3, 9.5, 10.2, 10.5]
  # a U-shaped niche
  - [1.5, 11.0, 1.8, 13.0]
  - [1.8, 11.0, 3.5, 11.3]
  - [3.5, 11.0, 3.8, 13.0]
  # scattered small posts
  - [10.5, 15.5, 10.8, 15.8]
  - [16.0, 3.0, 16.3, 3.3]
  - [5.5, 6.5, 5.8, 6.8]
starts:
  - [9.0, 5.0, 0.0]
  - [4.0, 4.0, 1.0]
  - [14.0, 9.0, 2.0]
  - [6.0, 11.5, -1.0]
  - [12.0, 16.6, 3.0]
