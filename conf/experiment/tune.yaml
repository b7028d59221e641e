# @package _global_
# Tune what goes with Isomap.12.2 in two_obstacles, the lowest of Isomap's 2-dim conditions
# there at round 100 of the paper grid (0.372), where the paper puts it near the top: is its
# lag a matter of settings?  Optuna (TPE, seeded) over CMA-ES's step size and population and
# Isomap's k; each trial is 5 runs of seed 0 to 100 evaluations, the objective their mean best.
#   python -m embedrl +experiment=tune                 (needs the `tune` extra)
# Stopped and started again, the study goes on (hydra/sweeper=optuna_resumable).  The best
# values are then evaluated afresh on seed 1, 20 runs, against the defaults (docs/tune/).
defaults:
  - override /hydra/sweeper: optuna_resumable
  - override /embedding: isomap
  - override /arena: two_obstacles

sensors: 12
dim: 2
runs: 5
max_evals: 100
sweep_name: tune
hydra:
  mode: MULTIRUN
  sweeper:
    n_trials: 24
    sampler:
      seed: 0
    params:
      es.sigma0: interval(0.05, 0.6)
      es.popsize: int(interval(6, 30))
      embedding.n_neighbors: int(interval(5, 30))
