# @package _global_
# IBP.24: 24 sonars, no reduction.
defaults:
  - override /embedding: identity
sensors: 24
