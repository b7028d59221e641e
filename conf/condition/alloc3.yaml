# @package _global_
# Alloc.3: 3 sonars whose directions evolve, an IBP over their raw readings.
defaults:
  - override /policy: allocation
policy:
  k: 3
