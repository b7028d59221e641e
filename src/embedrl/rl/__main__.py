"""``python -m embedrl.rl embedding=isomap sensors=72 dim=2 arena=one_obstacle``: PPO on the
paper's robots (``rl/ppo.py``), written like an evolution run so that the report draws its
curves beside CMA-ES's: ``metrics.csv`` with the same columns (``evaluations`` counts the
training episodes / 5, the fitness is the deterministic policy's, measured as CMA-ES's;
``robot_steps`` the frames so far), a checkpoint after every measurement.

A stopped run resumes from its last measurement: the networks, the optimizer, the counters
and torch's generator are restored; the episodes in flight at the stop are not (a new batch
starts from the five starts), so a resumed run is not the bytes of one never stopped, as an
evolution run is.
"""

from __future__ import annotations

import dataclasses
import io
import logging
import sys
from pathlib import Path

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from embedrl.cache import atomic_write_bytes, csv_text
from embedrl.config import UserError, run_cli
from embedrl.evolution.checkpoint import COLUMNS, fmt
from embedrl.evolution.validate import validate
from embedrl.paths import conf_dir

log = logging.getLogger("embedrl")
PPO_COLUMNS = [*COLUMNS, "robot_steps"]
LIBRARIES = ("torchrl", "sb3")


def validate_rl(cfg: DictConfig) -> None:
    from embedrl.rl.ppo import REWARDS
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
        import importlib.util
        if importlib.util.find_spec("stable_baselines3") is None:
            raise UserError("rl=sb3: stable-baselines3 is not installed "
                            "(pip install -e \".[sb3]\")")
        if rl.frames_per_batch % rl.envs:
            raise UserError(f"rl.frames_per_batch = {rl.frames_per_batch}: with rl=sb3 expected "
                            f"a multiple of rl.envs = {rl.envs} (SB3's rollout is n_steps a robot)")
    if rl.get("reward") not in REWARDS:
        raise UserError(f"rl.reward = {rl.get('reward')!r}: expected one of "
                        f"{', '.join(REWARDS)}")


def train(cfg: DictConfig, folder: Path) -> float:
    """All of ``cfg.runs`` PPO runs into ``folder``; returns the mean best fitness."""
    from embedrl.embedding.stage import embedding_name, fitted_embedding, physics_of
    from embedrl.evolution.loggers import close_logger, make_logger
    from embedrl.evolution.optimizers import run_seed
    from embedrl.rl.ppo import fitness_of
    from embedrl.sim import Arena

    name = embedding_name(cfg)
    validate(cfg, name)
    validate_rl(cfg)
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(folder / "config.yaml",
                       OmegaConf.to_yaml(OmegaConf.to_container(cfg, resolve=True)).encode())
    device = torch.device(cfg.device)
    physics = physics_of(cfg)
    arena = Arena.from_config(cfg.arena, device)
    embedding = None if name == "identity" else fitted_embedding(cfg)[0]
    metrics, checkpoint = folder / "metrics.csv", folder / "checkpoint.pt"
    state = torch.load(checkpoint, weights_only=False) if checkpoint.is_file() else None
    if state is None and metrics.exists():
        metrics.unlink()                    # rows without a checkpoint are measured again
    if state is not None:
        _restore_rows(metrics, state)
    best = state["best"] if state else []
    logger = make_logger(cfg, folder)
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
    from embedrl.report.draw import save
    from embedrl.report.run_plots import learning_curve_figure, read_metrics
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
        from embedrl.gym import SonarVectorEnv
        from embedrl.rl.sb3 import SB3Trainer, SB3VecEnv
        envs = SonarVectorEnv(num_envs=int(rl.envs), arena=arena, sensors=int(cfg.sensors),
                              embedding=embedding, reward=str(rl.reward),
                              progress=float(rl.progress), physics=physics, device=str(device),
                              collect_sensors=int(cfg.collect.sensors))
        return SB3Trainer(SB3VecEnv(envs), rl, seed=int(cfg.seed) * 1000 + run)
    from embedrl.rl.ppo import Trainer, make_agent, make_env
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
    import os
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


@hydra.main(config_path=str(conf_dir()), config_name="ppo", version_base="1.3")
def app(cfg: DictConfig):
    try:
        torch.set_num_threads(torch.get_num_threads())
        return train(cfg, Path(HydraConfig.get().runtime.output_dir))
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("stopped: the last measurement is saved; run the same command to resume",
              file=sys.stderr)
        sys.exit(130)


def check_command_line(argv: list[str]) -> None:
    """Bad values before Hydra starts: one line, exit status 2, nothing written."""
    from hydra import compose, initialize_config_dir
    from hydra.core.hydra_config import HydraConfig as H
    from hydra.errors import HydraException
    overrides = [a for a in argv if not a.startswith("-")]
    try:
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = compose(config_name="ppo", overrides=overrides, return_hydra_config=True)
    except HydraException as exc:
        raise UserError(str(exc).strip().splitlines()[0]) from None
    H.instance().set_config(cfg)
    name = cfg.hydra.runtime.choices.get("embedding")
    validate(cfg, name)
    validate_rl(cfg)


def cli(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if "-m" not in argv and "--multirun" not in argv and not {"--help", "-h", "--cfg", "-c"} \
            .intersection(a.split("=")[0] for a in argv):
        status = run_cli(check_command_line, argv)
        if status:
            return status
    app()
    return 0


if __name__ == "__main__":
    sys.exit(cli())
