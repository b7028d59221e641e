# @package _global_
# Isomap.24.2: 24 redundant sonars reduced to 2 dims.
defaults:
  - override /embedding: isomap
sensors: 24
dim: 2
