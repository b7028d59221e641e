"""What a run returns to Hydra: one number, the ``objective`` an optimizing sweeper
(``hydra/sweeper=optuna``) maximises.  Plain runs and grid sweeps return it too; nothing
else reads it (the report reads the run folders).

- ``mean_best``: the mean over runs of the best fitness each reached (the default; what the
  paper's curves end at);
- ``median_best``: their median, for a condition whose runs are bimodal (some reach 5 of 5,
  some never do) and a mean that one lucky run moves;
- ``mean_last_best``: the mean over runs of the last generation's best, which rewards a
  search that stays good rather than one that was lucky once.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from embedrl.config import UserError

OBJECTIVES = ("mean_best", "median_best", "mean_last_best")


def check_objective(cfg) -> None:
    """``objective``, where the config has one, is one of OBJECTIVES (else a UserError)."""
    if "objective" in cfg and cfg.objective not in OBJECTIVES:
        raise UserError(f"objective = {cfg.objective!r}: expected one of "
                        f"{', '.join(OBJECTIVES)}")


def objective(name: str, metrics: Path) -> float:
    """The objective ``name`` of a finished run folder's metrics.csv."""
    if name not in OBJECTIVES:
        raise UserError(f"objective = {name!r}: expected one of {', '.join(OBJECTIVES)}")
    with open(metrics, newline="") as f:
        rows = list(csv.DictReader(f))
    last = max(int(r["generation"]) for r in rows)
    runs = sorted({int(r["run"]) for r in rows})
    best_so_far = {int(r["run"]): float(r["best_so_far"]) for r in rows
                   if int(r["generation"]) == last}
    if name == "mean_last_best":
        return float(np.mean([float(r["best"]) for r in rows if int(r["generation"]) == last]))
    values = [best_so_far[r] for r in runs]
    return float(np.mean(values) if name == "mean_best" else np.median(values))
