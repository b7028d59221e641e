"""What a run is, written down once: a frozen ``RunSpec`` built and checked in one place
(``RunSpec.from_config``) from the composed config, or from a run folder's ``config.yaml``
(upgraded by ``legacy.read_config``).  Below it nothing reads a config: the loop, the
condition, the run folder and the logger take the spec or its parts.

Its parts are the components' own frozen values where they have one (``sim.Physics``,
``sim.faults.Faults``, ``evolution.engine.Engine``; a generated world's ``WorldSpec`` is
checked from ``arena``), and plain mappings where the component reads its own keys (the
embedding's parameters are its class's, an optimizer's its library's).

Why ``from_config`` constructors, not Hydra's structured configs: a group's options are
YAML files that users and plugins add, and an embedding's parameters are its class's (checked
by the class), not a schema's; several checks span groups (``collect.n_d`` against an
embedding's neighbours, ``faults.k`` against the sonars) and name values as the command
line spells them; and a folder written before a key existed must still read, which
``legacy.upgrade_config`` gives it and a schema would refuse first.

Plain Python: the command line is checked (``validate.py``) before torch loads.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from embedrl.config import embedding_name, plain_config
from embedrl.evolution.engine import Engine
from embedrl.evolution.validate import online_mode, validate
from embedrl.sim.faults import Faults, faults_of
from embedrl.sim.physics import Physics


@dataclass(frozen=True)
class Policy:
    """The ``policy`` group: an IBP of ``n_instances`` over the embedded readings, or an
    evolved ``allocation`` of ``k`` sonar directions over raw readings."""

    kind: str = "ibp"
    n_instances: int = 10
    k: int | None = None


@dataclass(frozen=True)
class Online:
    """The ``online`` group: ``mode`` off, align or raw; a refit every ``every``
    generations replaces ``fresh`` readings."""

    mode: str = "off"
    every: int = 5
    fresh: int = 300


@dataclass(frozen=True)
class RunSpec:
    """One run, as ``python -m embedrl`` composes it (see the module's docstring).

    config : the resolved config, as the run folder's ``config.yaml`` holds it
    embedding_name : the ``embedding`` option chosen (``isomap``; ``embedding`` where a
        folder's config does not say)
    arena : the ``arena`` group (an arena's keys, or a generated world's)
    collect, embedding, es, logger : those groups' keys (``embedding`` None: an allocation
        reads raw readings)
    """

    config: Mapping
    embedding_name: str = field(compare=False)   # for messages: a folder does not record it
    method: str = ""
    arena: Mapping = field(default_factory=dict)
    sensors: int = 72
    dim: int = 2
    runs: int = 1
    seed: int = 0
    device: str = "cpu"
    max_evals: int | None = None
    portable: bool = False
    sim: Physics = field(default_factory=Physics)
    collect: Mapping = field(default_factory=dict)
    embedding: Mapping | None = None
    policy: Policy = field(default_factory=Policy)
    es: Mapping = field(default_factory=dict)
    engine: Engine = field(default_factory=Engine)
    faults: Faults = field(default_factory=Faults)
    online: Online = field(default_factory=Online)
    logger: Mapping = field(default_factory=lambda: {"kind": "none"})

    @classmethod
    def from_config(cls, cfg, embedding: str | None = None, *, process: bool = True
                    ) -> RunSpec:
        """The spec of a composed config (Hydra's, or ``config.compose``'s) or of a folder's
        (a dict, ``legacy.read_config``), every value checked: a bad one is a ``UserError``
        naming it.  ``embedding``: the chosen option (default: Hydra's choice);
        ``process``: check that this process runs in the config's ``portable`` mode (a run
        does; a folder read back for its pictures or a report need not)."""
        if isinstance(cfg, RunSpec):
            return cfg
        name = embedding or embedding_name(cfg)
        config = plain_config(cfg)
        validate(config, name, process=process)
        policy = config.get("policy", {})
        kind = policy.get("kind", "ibp")
        online = config.get("online") or {}
        return cls(
            config=config, embedding_name=name, method=str(config.get("method", name)),
            arena=config.get("arena", {}), sensors=int(config["sensors"]),
            dim=int(config["dim"]), runs=int(config.get("runs", 1)),
            seed=int(config.get("seed", 0)), device=str(config.get("device", "cpu")),
            max_evals=config.get("max_evals"), portable=bool(config.get("portable", False)),
            sim=Physics(**config.get("sim", {})),
            collect=config.get("collect", {}),
            embedding=None if kind == "allocation" else config.get("embedding"),
            policy=Policy(kind=kind, n_instances=int(policy.get("n_instances", 10)),
                          k=policy.get("k") if kind == "allocation" else None),
            es=config.get("es", {}), engine=Engine.from_config(config.get("engine")),
            faults=faults_of(config),
            online=Online(mode=online_mode(config),
                          every=online.get("every", 5), fresh=online.get("fresh", 300)),
            logger=config.get("logger") or {"kind": "none"})

    @property
    def source(self) -> str:
        """How error messages name this run's embedding: ``embedding=isomap``."""
        return f"embedding={self.embedding_name}"

    def fitted_embedding(self, source: str | None = None):
        """(the embedding fitted on the chosen readings of ``sensors`` sonars, those
        readings), through the cache (``embedding/stage.py``)."""
        from embedrl.embedding.stage import fitted_embedding  # lazy: it loads torch
        return fitted_embedding(embedding=self.embedding, collect=self.collect,
                                physics=self.sim, sensors=self.sensors,
                                source=source or self.source)
