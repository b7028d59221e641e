# @package _global_
# The paper's thesis at more redundancy: does the reduction's lead over the raw readings grow
# with the sonars?  Isomap and Kernel PCA to 2 dims and the IBP over the raw readings, at 72,
# 120 and 360 sonars of a 360-sonar collection robot (one ray a degree), in two_obstacles,
# 20 runs, 250 evaluations (9 jobs; IBP.360 evolves 1,805 genes):
#   python -m embedrl +experiment=redundancy hydra/launcher=joblib
#   python -m embedrl.report results/redundancy --no-embeddings --against raw --out docs/scale
runs: 20
max_evals: 250
sweep_name: redundancy
dim: 2
collect:
  sensors: 360
defaults:
  - override /arena: two_obstacles
hydra:
  mode: MULTIRUN
  sweep:
    dir: results/redundancy       # committed, as results/paper (results/README.md)
  sweeper:
    params:
      embedding: isomap,kpca,identity
      sensors: 72,120,360
