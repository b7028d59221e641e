"""A run folder's condition rebuilt from what the folder keeps (``config.yaml`` and
``best_genomes.csv``, as a committed round does): the embedding (refitted from the cache,
exactly the one the run used: the fit is seeded and keyed by its config), the policy, the
arena and the physics.  For the report's pictures and ``python -m embedrl.evaluate``."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import yaml
from omegaconf import OmegaConf

from embedrl.config import UserError
from embedrl.embedding import Embedding
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation
from embedrl.sim import Arena, Physics


@dataclass
class Condition:
    config: dict
    embedding: Embedding | None      # None: raw readings (an evolved allocation)
    policy: IBP | Allocation
    arena: Arena
    physics: Physics
    sensors: int

    def evaluate(self, genomes: torch.Tensor, **kw):
        """``evolution.evaluate`` of ``genomes`` [G, n] on this condition, with its engine."""
        from embedrl.evolution.evaluate import engine_options, evaluate
        return evaluate(genomes, self.arena, self.sensors, self.embedding, self.policy,
                        self.physics, **{**engine_options(self.config.get("engine", {})), **kw})


def condition_of(folder: Path) -> Condition:
    """The condition of the run folder ``folder`` (a UserError if it cannot be rebuilt)."""
    from embedrl.embedding.collect import collect_readings, readings_for
    from embedrl.embedding.fitted import fit_cached
    from embedrl.embedding.registry import instantiate
    from embedrl.embedding.stage import physics_of

    config = yaml.safe_load((Path(folder) / "config.yaml").read_text())
    if str(config.get("online", {}).get("mode", "off")) not in ("off", "False"):
        raise UserError(f"{folder}: its runs refitted their embeddings online, and only its "
                        "checkpoint holds them; evaluate runs with online=off")
    cfg = OmegaConf.create(config)
    physics = physics_of(cfg)
    arena = Arena.from_config(cfg.arena, torch.device("cpu"))
    n_instances = int(cfg.policy.n_instances)
    if cfg.policy.get("kind", "ibp") == "allocation":
        policy = Allocation(int(cfg.policy.k), n_instances)
        return Condition(config, None, policy, arena, physics, int(cfg.policy.k))
    readings = readings_for(collect_readings(cfg.collect, physics), int(cfg.sensors))
    embedding = fit_cached(instantiate(OmegaConf.to_container(cfg.embedding), str(folder)),
                           readings)
    return Condition(config, embedding, IBP(n_instances, embedding.dim), arena, physics,
                     int(cfg.sensors))


def best_genomes(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """(fitness [runs], genomes [runs, n]) of best_genomes.csv: each run's best so far."""
    with open(Path(folder) / "best_genomes.csv", newline="") as f:
        rows = list(csv.reader(f))[1:]
    fitness = np.array([float(r[1]) for r in rows])
    genomes = np.array([[float(v) for v in r[2:]] for r in rows])
    return fitness, genomes
