# @package _global_
# PPO beside CMA-ES (docs/rl): raw 72, 24 and 6 sonars, Isomap.72.2 and KernelPCA.72.2, in
# both obstacle arenas, 3 runs each at the default budget (150 updates of 2048 robot-steps
# each; metrics.csv counts its episodes / 5 as evaluations).  For the PPO app:
#   python -m embedrl.rl +experiment=rl hydra/launcher=joblib
runs: 3
sweep_name: rl
hydra:
  mode: MULTIRUN
  sweep:
    dir: results/rl           # committed, as results/paper (results/README.md)
  sweeper:
    params:
      arena: one_obstacle,two_obstacles
      +condition: ibp72,ibp24,ibp6,isomap72_2,kpca72_2
