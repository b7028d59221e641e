# @package _global_
# Stable-Baselines3's PPO beside torchrl's and CMA-ES (docs/rl): the 72 raw sonars,
# Isomap.72.2 and KernelPCA.72.2 in both obstacle arenas, 3 runs each at the torchrl PPO's
# budget (150 updates of 2048 robot-steps).  For the PPO app:
#   python -m embedrl.rl +experiment=rl_sb3 hydra/launcher=joblib
defaults:
  - override /rl: sb3
runs: 3
sweep_name: rl
hydra:
  mode: MULTIRUN
  sweep:
    dir: results/rl           # beside the torchrl PPO's jobs (methods SB3PPO.*)
  sweeper:
    params:
      arena: one_obstacle,two_obstacles
      +condition: ibp72,isomap72_2,kpca72_2
