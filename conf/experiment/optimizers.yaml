# @package _global_
# Is IBP.72's lag its inputs', or full-covariance CMA-ES's in 365 dimensions?  Four inputs
# (IBP.72, IBP.24, IBP.6, Isomap.72.2) under every optimizer of the es group, both obstacle
# arenas, 20 runs of 250 evaluations each:
#   python -m embedrl +experiment=optimizers hydra/launcher=joblib hydra.launcher.n_jobs=2
# es=cma is not run again: its jobs are the paper grid's (results/paper, cut at 250
# evaluations by the report):
#   python -m embedrl.report.optimizers results/optimizers results/paper --out docs/optimizers
# pgpe, cem need evotorch and oneplusone, ngopt nevergrad: pip install "embedrl[optimizers]".
runs: 20
max_evals: 250
sweep_name: optimizers
hydra:
  mode: MULTIRUN
  sweep:
    dir: results/optimizers       # committed, as results/paper (results/README.md)
  sweeper:
    params:
      arena: one_obstacle,two_obstacles
      +condition: ibp72,ibp24,ibp6,isomap72_2
      es: sep_cma,pgpe,cem,oneplusone,ngopt
