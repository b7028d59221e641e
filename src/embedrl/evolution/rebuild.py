"""A run folder's condition rebuilt from what the folder keeps (``config.yaml`` and
``best_genomes.csv``, as a committed round does): the embedding (refitted from the cache,
exactly the one the run used: the fit is seeded and keyed by its config), the policy, the
arena and the physics, as ``condition.Condition``.  For the report's pictures and
``python -m embedrl.evaluate``."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from embedrl.config import UserError
from embedrl.evolution.condition import Condition


def condition_of(folder: Path) -> Condition:
    """The condition of the run folder ``folder`` (a UserError if it cannot be rebuilt)."""
    from embedrl.evolution.legacy import read_config
    config = read_config(Path(folder) / "config.yaml")
    if config.online.mode != "off":
        raise UserError(f"{folder}: its runs refitted their embeddings online, and only its "
                        "checkpoint holds them; evaluate runs with online=off")
    return Condition.from_config(config, device="cpu", source=str(folder))


def best_genomes(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """(fitness [runs], genomes [runs, n]) of best_genomes.csv: each run's best so far."""
    with open(Path(folder) / "best_genomes.csv", newline="") as f:
        rows = list(csv.reader(f))[1:]
    fitness = np.array([float(r[1]) for r in rows])
    genomes = np.array([[float(v) for v in r[2:]] for r in rows])
    return fitness, genomes
