# python -m embedrl.rl rl=sb3: Stable-Baselines3's PPO (rl/sb3.py) on embedrl.gym's vector env,
# with the torchrl PPO's hyper-parameters (SB3's n_steps = frames_per_batch / envs). The
# `sb3` extra: pip install -e ".[sb3]".
defaults:
  - default
  - _self_

library: sb3
name: SB3PPO           # SB3PPO.Isomap.72.2: beside PPO.Isomap.72.2 in one folder
