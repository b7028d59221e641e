# @package _global_
# IBP.3: 3 equiangular sonars, no reduction (the paper's baseline).
defaults:
  - override /embedding: identity
sensors: 3
