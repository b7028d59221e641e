# @package _global_
# The paper's whole grid (Table I x three task arenas, 20 runs each), as one sweep:
#   python -m embedrl +experiment=paper                 (basic launcher, one job at a time)
#   python -m embedrl +experiment=paper hydra/launcher=joblib
#   python -m embedrl +experiment=paper hydra/launcher=ray            (a Ray cluster)
#   python -m embedrl +experiment=paper hydra/launcher=submitit_slurm (Slurm)
# The basic sweeper takes the product of the lists below; jobs outside Table I (identity
# with dim 5 or 10, 4 or 3 sensors reduced, 6 sensors to 10 dims) end at once as skipped.
runs: 20
max_evals: 1000
paper_grid: true
sweep_name: paper
hydra:
  mode: MULTIRUN
  # the committed grid: the same command continues it on any machine (results/README.md)
  sweep:
    dir: results/paper
  sweeper:
    params:
      arena: empty,one_obstacle,two_obstacles
      embedding: identity,isomap,kpca
      sensors: 72,24,12,6,4,3
      dim: 10,5,2
