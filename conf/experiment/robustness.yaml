# @package _global_
# Redundancy under faults: evolve with noisy sonars, then test the best genomes with dead
# ones (python -m embedrl.evaluate).  The clean twins of these runs are the paper grid's
# (same seeds and budget): results/paper.
#   python -m embedrl +experiment=robustness hydra/launcher=joblib
runs: 20
max_evals: 100
sweep_name: robustness
defaults:
  - override /faults: noise
faults:
  sigma: 0.05
hydra:
  mode: MULTIRUN
  sweep:
    dir: results/robustness       # committed, as results/paper (results/README.md)
  sweeper:
    params:
      arena: one_obstacle,two_obstacles
      +condition: isomap72_2,kpca72_2,ibp72,ibp6
