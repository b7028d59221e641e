"""The fast loop's kernels compiled into numba's on-disk cache once, before anything needs them.

numba compiles a kernel for each variant of the loop at its first call, and keeps the
machine code beside the sources (``kernel_cache.py``: recompiled after any edit of them).  On
a new checkout that is some 35 s of one core, paid by the first run, or by every process of
a test run that starts before one of them has written the cache.  ``warm_up`` calls each
variant once on a few genomes and 40 steps: ``make setup`` runs it with the install, and
``make test`` before its workers start (``tests/warm_kernels.py``)."""

from __future__ import annotations

import torch

from embedrl.config import compose
from embedrl.embedding.stage import build_embedding
from embedrl.evolution.engine import Engine
from embedrl.evolution.evaluate import evaluate, fault_keys
from embedrl.evolution.loop import first_population
from embedrl.evolution.spec import RunSpec
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation
from embedrl.sim import Arena, Physics
from embedrl.sim.faults import Faults

SENSORS = 6


def warm_up() -> None:
    """Every variant a run takes: raw readings (identity) and the line projection (Isomap,
    Kernel PCA, plugins), faults, recorded paths (a run's pictures), lap skipping on and
    off, an evolved allocation.  The embeddings are fitted on random readings: the kernels
    depend on the types, not the values, and no collection is run or cached."""
    physics = Physics(max_steps=40)
    arena = Arena.load("one_obstacle")
    readings = torch.rand(100, SENSORS, generator=torch.Generator().manual_seed(0))
    fast = Engine(kind="fast")
    for name in ("identity", "isomap"):
        spec = RunSpec.from_config(compose([f"embedding={name}", f"sensors={SENSORS}", "dim=2"]))
        embedding = build_embedding(spec.embedding, f"embedding={name}").fit(readings)
        policy = IBP(5, embedding.dim)
        _, genomes = first_population(spec.es, policy.n_params, 0, 1)
        keys = fault_keys(0, 1, 1, genomes.shape[0], arena.starts.shape[0])
        for variant in ({}, {"record": True}, {"engine": Engine(kind="fast", laps="off")},
                        {"faults": Faults("dead", p=0.1), "fault_keys": keys}):
            evaluate(genomes, arena=arena, sensors=SENSORS, embedding=embedding, policy=policy,
                     physics=physics, **{"engine": fast, **variant})
    policy = Allocation(3, 2)
    _, genomes = first_population(spec.es, policy.n_params, 0, 1)
    evaluate(genomes, arena=arena, sensors=3, embedding=None, policy=policy, physics=physics,
             engine=fast)


if __name__ == "__main__":
    warm_up()
