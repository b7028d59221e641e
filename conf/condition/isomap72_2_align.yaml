# @package _global_
# Isomap.72.2 with online refits aligned to the old images (online=align), its fresh
# readings cast in the worlds it is trained in; only where those worlds change (a
# distribution of generated worlds): elsewhere the sweep skips it.
defaults:
  - override /embedding: isomap
  - override /online: align
sensors: 72
dim: 2
only_arenas: [generated-o2-s0-k4]
