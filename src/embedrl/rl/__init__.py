"""Reinforcement learning on the same robots: PPO from torchrl's parts (``ppo.py``) and
Stable-Baselines3's (``sb3.py``), run by ``python -m embedrl.rl`` (``__main__.py``: the command
line, checked by ``validate.py``; ``run.py``: a job)."""
