"""The ``rl`` group checked, in plain Python: the command line is checked before torch loads."""

from __future__ import annotations

import importlib.util

from omegaconf import DictConfig

from embedrl.config import UserError

LIBRARIES = ("torchrl", "sb3")
REWARDS = ("paper", "progress")     # rl.reward's choices (ppo.py)


def validate_rl(cfg: DictConfig) -> None:
    rl = cfg.rl

    def check(key, ok, want):
        value = rl.get(key)
        if isinstance(value, bool) or not isinstance(value, int | float) or not ok(value):
            raise UserError(f"rl.{key} = {value!r}: expected {want}")

    for key in ("updates", "envs", "epochs", "minibatch", "hidden", "eval_every", "max_steps"):
        check(key, lambda v: isinstance(v, int) and v >= 1, "an integer >= 1")
    check("frames_per_batch", lambda v: isinstance(v, int) and v >= rl.envs,
          f"an integer >= rl.envs = {rl.envs}")
    for key in ("lr", "clip", "max_grad_norm"):
        check(key, lambda v: v > 0, "a number > 0")
    for key in ("gamma", "lmbda"):
        check(key, lambda v: 0 < v <= 1, "a number in (0, 1]")
    check("entropy", lambda v: v >= 0, "a number >= 0")
    check("progress", lambda v: v >= 0, "a number >= 0 (reward per metre)")
    if rl.get("library") not in LIBRARIES:
        raise UserError(f"rl.library = {rl.get('library')!r}: expected one of "
                        f"{', '.join(LIBRARIES)} (rl=sb3 selects Stable-Baselines3)")
    if rl.library == "sb3":
        if importlib.util.find_spec("stable_baselines3") is None:
            raise UserError("rl=sb3: stable-baselines3 is not installed "
                            "(pip install -e \".[sb3]\")")
        if rl.frames_per_batch % rl.envs:
            raise UserError(f"rl.frames_per_batch = {rl.frames_per_batch}: with rl=sb3 expected "
                            f"a multiple of rl.envs = {rl.envs} (SB3's rollout is n_steps a robot)")
    if rl.get("reward") not in REWARDS:
        raise UserError(f"rl.reward = {rl.get('reward')!r}: expected one of "
                        f"{', '.join(REWARDS)}")
