"""A run folder's condition rebuilt from what the folder keeps (``config.yaml`` and
``best_genomes.csv``, as a committed round does): the embedding (refitted from the cache,
exactly the one the run used: the fit is seeded and keyed by its config), the policy, the
arena and the physics, as ``condition.Condition``.  For the report's pictures and
``python -m embedrl.evaluate``."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from embedrl.cache import loads
from embedrl.config import UserError
from embedrl.evolution.condition import Condition
from embedrl.evolution.legacy import CheckpointUnpickler, read_config, upgrade_state
from embedrl.evolution.state import any_unrecorded
from embedrl.evolution.validate import online_mode


def condition_of(folder: Path, refitted: bool = False) -> Condition:
    """The condition of the run folder ``folder`` (a UserError if it cannot be rebuilt).
    ``refitted``: the caller gives each run of an online run its own embedding
    (``run_embeddings``); otherwise such a run is refused."""
    config = read_config(Path(folder) / "config.yaml")
    if online_mode(config) != "off" and not refitted:
        raise UserError(f"{folder}: its runs refitted their embeddings online, and only its "
                        "checkpoint holds them; evaluate runs with online=off")
    return Condition.from_config(config, device="cpu", source=str(folder))


def run_embeddings(folder: Path) -> list | None:
    """Each run's embedding when its best genome scored (an entry None: the condition's
    fitted one), where its runs refitted them online: read from ``checkpoint.pkl`` without
    touching the folder.  A best genome is read through that embedding, not a later refit:
    its fitness was earned through it.  None where every run used the condition's own."""
    folder = Path(folder)
    if online_mode(read_config(folder / "config.yaml")) == "off":
        return None
    path = folder / "checkpoint.pkl"
    if not path.is_file():
        raise UserError(f"{folder}: its runs refitted their embeddings online and only "
                        "checkpoint.pkl holds them (a committed round keeps none): run the job "
                        "again (it repeats bit for bit) to write it")
    state = upgrade_state(loads(path.read_bytes(), CheckpointUnpickler), lambda _: [])
    kept = state.best_embeddings
    if any_unrecorded(kept):
        raise UserError(f"{path} was written before checkpoints kept the embedding each best "
                        "genome scored under: run the job again (it repeats bit for bit)")
    return kept


def best_genomes(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """(fitness [runs], genomes [runs, n]) of best_genomes.csv: each run's best so far."""
    with open(Path(folder) / "best_genomes.csv", newline="") as f:
        rows = list(csv.reader(f))[1:]
    fitness = np.array([float(r[1]) for r in rows])
    genomes = np.array([[float(v) for v in r[2:]] for r in rows])
    return fitness, genomes
