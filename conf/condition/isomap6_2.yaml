# @package _global_
# Isomap.6.2: 6 redundant sonars reduced to 2 dims.
defaults:
  - override /embedding: isomap
sensors: 6
dim: 2
