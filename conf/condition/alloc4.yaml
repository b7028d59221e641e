# @package _global_
# Alloc.4: 4 sonars whose directions evolve, an IBP over their raw readings.
defaults:
  - override /policy: allocation
policy:
  k: 4
