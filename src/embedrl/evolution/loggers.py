"""Each generation's numbers to an experiment tracker, through torchrl's loggers (config
group ``logger``: none, csv, tensorboard, mlflow, wandb).  metrics.csv stays the record;
the logger gets, at step = evaluations, per run ``run<r>/best``, ``mean``, ``sigma``,
``successes`` and ``best_so_far``, and the generation's ``robot_steps_per_s``; the run's
whole config goes in as hyperparameters once."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from embedrl.config import UserError

KINDS = ("none", "csv", "tensorboard", "mlflow", "wandb")
SCALARS = ("best", "mean", "sigma", "successes", "best_so_far")


def check_logger(node) -> None:
    """The ``logger`` group's kind checked; a UserError names a bad one."""
    kind = str(node.get("kind", "none"))
    if kind not in KINDS:
        raise UserError(f"logger.kind = {kind!r}: expected one of {', '.join(KINDS)} (choose "
                        "with logger=...)")


def make_logger(node: Mapping, config: Mapping, folder: Path):
    """torchrl's logger for the ``logger`` group ``node`` writing below the run folder (None:
    none), the run's resolved ``config`` logged as its hyperparameters."""
    node = node or {"kind": "none"}
    check_logger(node)
    kind = str(node.get("kind", "none"))
    if kind == "none":
        return None
    # lazy: torchrl, loaded only here
    from torchrl.record.loggers import get_logger
    name = f"{config.get('method', 'embedrl')}"
    try:
        if kind in ("csv", "tensorboard"):
            logger = get_logger(kind, str(folder / str(node.get("dir", "logs"))), name)
        elif kind == "mlflow":       # torchrl takes the logger's name as the tracking URI
            # a plain path (torchrl turns its name into a Path, which mangles file:// URIs)
            uri = node.get("tracking_uri") or str((folder / "mlruns").resolve())
            if "://" not in uri or uri.startswith("file:"):
                # MLflow 3 keeps its file store for existing users only; a run folder's
                # own store is what a user without a tracking server wants
                os.environ.setdefault("MLFLOW_ALLOW_FILE_STORE", "true")
            logger = get_logger(kind, str(uri), name)
        else:
            logger = get_logger(kind, str(folder), name, wandb_kwargs={
                "offline": bool(node.get("offline", True)),
                "project": str(node.get("project", "embedrl"))})
    except ImportError as exc:
        raise UserError(f"logger={kind} needs its package ({exc.name}): pip install "
                        "'embedrl[loggers]'") from None
    logger.log_hparams(flat_config(dict(config)))
    return logger


def flat_config(config: dict, prefix: str = "") -> dict:
    """{"es.sigma0": 0.25, ...}: what every tracker takes as hyperparameters (scalars and
    strings; lists and nulls as their text)."""
    out = {}
    for key, value in config.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flat_config(value, f"{name}."))
        elif isinstance(value, bool | int | float | str):
            out[name] = value
        else:
            out[name] = str(value)
    return out


def log_generation(logger, rows: list[dict], steps_per_s: float) -> None:
    """One generation's rows (metrics.csv's, as written) at step = their evaluations."""
    if logger is None:
        return
    step = int(rows[0]["evaluations"])
    for row in rows:
        for key in SCALARS:
            logger.log_scalar(f"run{row['run']}/{key}", float(row[key]), step=step)
    logger.log_scalar("robot_steps_per_s", float(steps_per_s), step=step)


def close_logger(logger) -> None:
    """Flush and close what each tracker keeps open."""
    if logger is None:
        return
    experiment = getattr(logger, "experiment", None)
    for method in ("flush", "close", "finish"):
        fn = getattr(experiment, method, None)
        if callable(fn):
            fn()
    if type(logger).__name__ == "MLFlowLogger":
        # lazy: mlflow comes with the loggers extra
        import mlflow
        mlflow.end_run()
