# @package _global_
# IBP.4: 4 equiangular sonars, no reduction (the paper's baseline).
defaults:
  - override /embedding: identity
sensors: 4
