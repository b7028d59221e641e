# @package _global_
# Isomap.72.2: 72 redundant sonars reduced to 2 dims.
defaults:
  - override /embedding: isomap
sensors: 72
dim: 2
