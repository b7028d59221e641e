# @package _global_
# IBP.72: all 72 sonars, no reduction.
defaults:
  - override /embedding: identity
sensors: 72
