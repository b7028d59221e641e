"""One experimental condition: what a genome is evaluated in, built from a config in one
place (``Condition.from_config``) for the evolution loop, the rebuild of a run folder
(``rebuild.condition_of``) and the reports.

A condition is the arena, the physics, the policy (an IBP over the fitted embedding, or an
evolved sensor ``Allocation`` over raw readings), the sonars it reads and the engine that
runs its episodes; ``evaluate`` scores genomes in it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

import torch
from omegaconf import OmegaConf

from embedrl.embedding import Embedding
from embedrl.evolution.engine import Engine
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation
from embedrl.sim import Arena, Physics
from embedrl.sim.generate import training_seeds


@dataclass(frozen=True)
class Condition:
    """What a genome is evaluated in.

    config : the config it was built from (the app's DictConfig, or a folder's dict)
    embedding : the fitted embedding (None: raw readings, for an evolved allocation)
    policy : ``IBP`` or ``Allocation``, the genome's layout
    arena, physics : the world and the robot
    sensors : the sonars the policy reads (an allocation's k)
    engine : the loop that runs the episodes, and its settings
    """

    config: Mapping
    embedding: Embedding | None
    policy: IBP | Allocation
    arena: Arena
    physics: Physics
    sensors: int
    engine: Engine

    @classmethod
    def from_config(cls, cfg, *, device: torch.device | str | None = None,
                    source: str | None = None) -> Condition:
        """The condition of a composed config ``cfg`` (or a run folder's, as an OmegaConf
        node): stage 1 and 2 (readings, fitted embedding) through the cache, so the same
        config gives the same embedding.  ``device`` defaults to ``cfg.device``; ``source``
        names the config in error messages (default: its embedding option)."""
        # lazy: embedding.stage loads numba, scipy; this module does not
        from embedrl.embedding.stage import fitted_embedding, physics_of
        physics = physics_of(cfg)
        arena = Arena.from_config(cfg.arena, torch.device(device or cfg.get("device", "cpu")))
        engine = Engine.from_config(cfg.get("engine"))
        n_instances = int(cfg.policy.n_instances)
        if cfg.policy.get("kind", "ibp") == "allocation":
            # evolved sensor directions over raw readings: no collection, no embedding
            k = int(cfg.policy.k)
            return cls(config=cfg, embedding=None, policy=Allocation(k, n_instances),
                       arena=arena, physics=physics, sensors=k, engine=engine)
        embedding, _ = fitted_embedding(cfg, source=source)
        return cls(config=cfg, embedding=embedding, policy=IBP(n_instances, embedding.dim),
                   arena=arena, physics=physics, sensors=int(cfg.sensors), engine=engine)

    def with_embedding(self, embedding: Embedding) -> Condition:
        """This condition with another fitted embedding (a run's, after online refits)."""
        return dataclasses.replace(self, embedding=embedding)

    def with_arena(self, arena: Arena) -> Condition:
        """This condition in another world (a generation's drawn world, a held-out one)."""
        return dataclasses.replace(self, arena=arena.to(self.arena.device))

    def arenas(self, generation: int) -> list[Arena]:
        """The worlds generation ``generation`` (1, 2, ...) is evaluated in: this condition's
        arena, or with ``arena.per_generation`` k > 0 (``arena=generated``) k worlds drawn
        for that generation (``generate.training_seeds``), the same for every run."""
        spec = self.config.get("arena")
        k = int(spec.get("per_generation", 0) or 0) if spec is not None else 0
        if k == 0:
            return [self.arena]

        spec = OmegaConf.to_container(spec, resolve=True) if OmegaConf.is_config(spec) \
            else dict(spec)
        keep = {key: v for key, v in spec.items()
                if key not in ("name", "folder", "seed", "per_generation")}
        return [Arena.generate(int(s), device=self.arena.device, **keep)
                for s in training_seeds(int(spec["seed"]), generation, k)]

    def evaluate(self, genomes: torch.Tensor, *, engine: Engine | None = None, **kw):
        """``evolution.evaluate`` of ``genomes`` [G, n] in this condition, with its engine
        (or ``engine``); ``kw``: ``record``, ``faults``, ``fault_keys``, ``timing``."""
        # lazy: evolution.evaluate loads numba, scipy; this module does not
        from embedrl.evolution.evaluate import evaluate
        return evaluate(genomes, arena=self.arena, sensors=self.sensors,
                        embedding=self.embedding, policy=self.policy, physics=self.physics,
                        engine=engine or self.engine, **kw)
