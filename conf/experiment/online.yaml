# @package _global_
# Issue 10, question 2 (the paper's section VII): does refitting the embedding online help,
# and does the alignment ("isomorphism mechanism") matter?
#   python -m embedrl +experiment=online hydra/launcher=joblib
runs: 20
max_evals: 1000
sweep_name: online
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      arena: one_obstacle,two_obstacles
      embedding: isomap
      sensors: 72,24
      dim: 2
      online: off,align,raw
