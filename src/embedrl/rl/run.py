"""One ``python -m embedrl.rl`` job: ``cfg.runs`` PPO runs into a folder, written like an
evolution run (``metrics.csv``, a checkpoint after every measurement); the command line and
its checks are ``__main__.py``'s."""

from __future__ import annotations

import dataclasses
import io
import logging
import os
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf

from embedrl.cache import atomic_write_bytes, csv_text
from embedrl.config import embedding_name
from embedrl.evolution.checkpoint import COLUMNS, fmt
from embedrl.evolution.loggers import close_logger, make_logger
from embedrl.evolution.optimizers import run_seed
from embedrl.evolution.spec import RunSpec
from embedrl.gym import SonarVectorEnv
from embedrl.report.draw import save
from embedrl.report.run_plots import learning_curve_figure
from embedrl.rl.ppo import Trainer, fitness_of, make_agent, make_env
from embedrl.rl.sb3 import SB3Trainer, SB3VecEnv
from embedrl.rl.validate import validate_rl
from embedrl.runs import read_metrics
from embedrl.sim import Arena

log = logging.getLogger("embedrl")
PPO_COLUMNS = [*COLUMNS, "robot_steps"]


def train(cfg: DictConfig, folder: Path) -> float:
    """All of ``cfg.runs`` PPO runs into ``folder``; returns the mean best fitness."""
    name = embedding_name(cfg)
    validate_rl(cfg)
    spec = RunSpec.from_config(cfg, name)
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(folder / "config.yaml",
                       OmegaConf.to_yaml(OmegaConf.to_container(cfg, resolve=True)).encode())
    device = torch.device(cfg.device)
    physics = spec.sim
    arena = Arena.from_config(spec.arena, device)
    embedding = None if name == "identity" else spec.fitted_embedding()[0]
    metrics, checkpoint = folder / "metrics.csv", folder / "checkpoint.pt"
    state = torch.load(checkpoint, weights_only=False) if checkpoint.is_file() else None
    if state is None and metrics.exists():
        metrics.unlink()                    # rows without a checkpoint are measured again
    if state is not None:
        _restore_rows(metrics, state)
    best = state["best"] if state else []
    logger = make_logger(spec.logger, spec.config, folder)
    for run in range(state["run"] if state else 0, int(cfg.runs)):
        torch.manual_seed(int(run_seed(int(cfg.seed), run).generate_state(1)[0]))
        # training episodes time out at rl.max_steps; the measurement keeps sim.max_steps
        training = dataclasses.replace(physics, max_steps=min(int(cfg.rl.max_steps),
                                                              physics.max_steps))
        trainer = _trainer(cfg, arena, training, embedding, device, run)
        best_so_far = -float("inf")
        if state is not None and state["run"] == run and state["trainer"] is not None:
            trainer.load_state_dict(state["trainer"])
            best_so_far = state["best_so_far"]
        left = int(cfg.rl.updates) - trainer.updates
        if left > 0:
            for data in trainer.collector(left):
                stats = trainer.update(data)
                if trainer.updates % int(cfg.rl.eval_every) and trainer.updates < cfg.rl.updates:
                    continue
                fitness, goals, _ = fitness_of(trainer.agent, arena, int(cfg.sensors),
                                               physics, embedding)
                best_so_far = max(best_so_far, fitness)
                row = {"run": run, "generation": trainer.updates,
                       "evaluations": fmt(trainer.episodes / 5), "best": fmt(fitness),
                       "mean": fmt(fitness), "worst": fmt(fitness),
                       "best_so_far": fmt(best_so_far), "sigma": fmt(stats["scale"]),
                       "successes": goals, "robot_steps": trainer.frames}
                # the checkpoint first, holding its row: a kill between the two leaves a
                # row the resumed run writes from the checkpoint, never one it measures again
                text = _row_bytes(metrics, row)
                state = {"run": run, "trainer": trainer.state_dict(), "best": best,
                         "best_so_far": best_so_far, "csv_tail": text,
                         "csv_bytes": _size(metrics) + len(text)}
                _save(checkpoint, state)
                _append(metrics, text)
                if logger is not None:
                    for key in ("best", "best_so_far", "sigma", "successes"):
                        logger.log_scalar(f"run{run}/{key}", float(row[key]),
                                          step=trainer.frames)
                log.info("run %d update %d/%d  episodes %d  fitness %.4f (%d of 5 goals)  "
                         "best so far %.4f", run, trainer.updates, cfg.rl.updates,
                         trainer.episodes, fitness, goals, best_so_far)
        best.append(best_so_far)
        state = {**(state or {}), "run": run + 1, "best": best, "csv_bytes": _size(metrics),
                 "csv_tail": b"", "trainer": None}
        _save(checkpoint, state)
    close_logger(logger)
    save(learning_curve_figure(read_metrics(metrics), f"{cfg.method} in '{cfg.arena.name}'"),
         folder / "learning_curve.png")
    value = sum(best) / len(best)
    log.info("%s in %s: mean best fitness %.4f over %d runs; results in %s", cfg.method,
             cfg.arena.name, value, len(best), folder)
    return value


def _trainer(cfg: DictConfig, arena, physics, embedding, device, run: int):
    """rl.library's PPO on ``rl.envs`` robots: torchrl's parts (rl/ppo.py) or SB3's
    (rl/sb3.py, on embedrl.gym's vector env)."""
    rl = cfg.rl
    if rl.library == "sb3":
        envs = SonarVectorEnv(num_envs=int(rl.envs), arena=arena, sensors=int(cfg.sensors),
                              embedding=embedding, reward=str(rl.reward),
                              progress=float(rl.progress), physics=physics, device=str(device),
                              collect_sensors=int(cfg.collect.sensors))
        return SB3Trainer(SB3VecEnv(envs), rl, seed=int(cfg.seed) * 1000 + run)
    env, obs_key = make_env(arena, int(cfg.sensors), int(rl.envs), physics, embedding,
                            str(rl.reward), float(rl.progress), device,
                            collect_sensors=int(cfg.collect.sensors))
    env.set_seed(int(cfg.seed) * 1000 + run)
    return Trainer(env, make_agent(env, obs_key, int(rl.hidden)), rl)


def _save(checkpoint: Path, state: dict) -> None:
    buf = io.BytesIO()
    torch.save(state, buf)
    atomic_write_bytes(checkpoint, buf.getvalue())


def _size(path: Path) -> int:
    return path.stat().st_size if path.is_file() else 0


def _row_bytes(path: Path, row: dict) -> bytes:
    """The bytes that append ``row`` to ``path`` (with the header if it is new)."""
    return csv_text([row], PPO_COLUMNS, header=_size(path) == 0).encode()


def _append(path: Path, text: bytes) -> None:
    with open(path, "ab") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())


def _restore_rows(path: Path, state: dict) -> None:
    """``metrics.csv`` as the checkpoint saw it: rows after it cut, its own row written."""
    size, tail = state["csv_bytes"], state.get("csv_tail", b"")
    if _size(path) > size:
        with open(path, "r+b") as f:
            f.truncate(size)
    elif _size(path) == size - len(tail) and tail:
        _append(path, tail)
