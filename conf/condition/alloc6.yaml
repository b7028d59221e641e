# @package _global_
# Alloc.6: 6 sonars whose directions evolve, an IBP over their raw readings.
defaults:
  - override /policy: allocation
policy:
  k: 6
