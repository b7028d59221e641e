# @package _global_
# The embedding's data as a factor: would the ranking of embeddings survive another
# collection of training readings?  Four reductions in two_obstacles fitted to collections
# 1 to 4 (collection 0 is the paper grid's: results/paper, cut at 250 evaluations by the
# report), 20 runs, 250 evaluations; folders tell collections apart (Isomap.72.2+collect3).
#   python -m embedrl +experiment=collections hydra/launcher=joblib
runs: 20
max_evals: 250
sweep_name: collections
defaults:
  - override /arena: two_obstacles
hydra:
  mode: MULTIRUN
  sweep:
    dir: results/collections      # committed, as results/paper (results/README.md)
  sweeper:
    params:
      +condition: isomap72_2,isomap12_2,isomap6_2,kpca72_2
      collect.seed: 1,2,3,4
