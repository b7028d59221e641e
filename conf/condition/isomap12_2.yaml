# @package _global_
# Isomap.12.2: 12 redundant sonars reduced to 2 dims.
defaults:
  - override /embedding: isomap
sensors: 12
dim: 2
