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

from embedrl.embedding import Embedding
from embedrl.evolution.engine import Engine
from embedrl.evolution.spec import RunSpec
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation
from embedrl.sim import Arena, Physics
from embedrl.sim.generate import training_seeds


@dataclass(frozen=True)
class Condition:
    """What a genome is evaluated in.

    spec : the run it belongs to (``evolution/spec.py``)
    embedding : the fitted embedding (None: raw readings, for an evolved allocation)
    policy : ``IBP`` or ``Allocation``, the genome's layout
    arena, physics : the world and the robot
    sensors : the sonars the policy reads (an allocation's k)
    engine : the loop that runs the episodes, and its settings
    """

    spec: RunSpec
    embedding: Embedding | None
    policy: IBP | Allocation
    arena: Arena
    physics: Physics
    sensors: int
    engine: Engine

    @classmethod
    def from_config(cls, cfg, *, device: torch.device | str | None = None,
                    source: str | None = None) -> Condition:
        """The condition of a run spec, or of a config it is built from (``RunSpec.
        from_config``: a composed config, or a run folder's): stage 1 and 2 (readings,
        fitted embedding) through the cache, so the same run gives the same embedding.
        ``device`` defaults to the spec's; ``source`` names it in error messages (default:
        its embedding option)."""
        spec = RunSpec.from_config(cfg, process=False)   # a spec passes through as it is
        arena = Arena.from_config(spec.arena, torch.device(device or spec.device))
        if spec.policy.kind == "allocation":
            # evolved sensor directions over raw readings: no collection, no embedding
            k = int(spec.policy.k)
            return cls(spec=spec, embedding=None, policy=Allocation(k, spec.policy.n_instances),
                       arena=arena, physics=spec.sim, sensors=k, engine=spec.engine)
        embedding, _ = spec.fitted_embedding(source)
        return cls(spec=spec, embedding=embedding,
                   policy=IBP(spec.policy.n_instances, embedding.dim), arena=arena,
                   physics=spec.sim, sensors=spec.sensors, engine=spec.engine)

    @property
    def config(self) -> Mapping:
        """The resolved config of its run (``spec.config``)."""
        return self.spec.config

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
        world = self.spec.arena
        k = int(world.get("per_generation", 0) or 0)
        if k == 0:
            return [self.arena]
        keep = {key: v for key, v in world.items()
                if key not in ("name", "folder", "seed", "per_generation")}
        return [Arena.generate(int(s), device=self.arena.device, **keep)
                for s in training_seeds(int(world["seed"]), generation, k)]

    def evaluate(self, genomes: torch.Tensor, *, engine: Engine | None = None, **kw):
        """``evolution.evaluate`` of ``genomes`` [G, n] in this condition, with its engine
        (or ``engine``); ``kw``: ``record``, ``faults``, ``fault_keys``, ``timing``."""
        # lazy: evolution.evaluate loads numba, scipy; this module does not
        from embedrl.evolution.evaluate import evaluate
        return evaluate(genomes, arena=self.arena, sensors=self.sensors,
                        embedding=self.embedding, policy=self.policy, physics=self.physics,
                        engine=engine or self.engine, **kw)
