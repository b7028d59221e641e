# @package _global_
# IBP.6: 6 equiangular sonars, no reduction (the paper's baseline).
defaults:
  - override /embedding: identity
sensors: 6
