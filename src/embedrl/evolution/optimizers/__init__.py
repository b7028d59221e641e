"""Optimizers of the flat genome (config group ``es``), one small interface over libraries.

    optimizer = make_optimizer(spec.es)            # no work: the group only
    state = optimizer.start(n, seed, runs)         # run r draws from run_seed(seed, r)
    genomes = optimizer.ask(state)                 # [runs, popsize, n] float64
    state = optimizer.tell(state, genomes, fitness)   # fitness [runs, popsize], maximised

``state`` is whatever the library keeps (pycma's strategies, EvoTorch's state tuples,
nevergrad's optimizers) and pickles into the run's checkpoint.  ``ask`` is a deterministic
function of the seed and of what was told, for every optimizer here, so a folder with only
``fitness.npy`` resumes by replaying it (``loop.replay``; tested for each one).

The algorithms are the libraries' own; this package adapts them: pycma (``cma``,
``sep_cma``), EvoTorch's functional API (``pgpe``, ``cem``), nevergrad (``oneplusone``,
``ngopt``).  A new one is a class with the five methods of ``base.Optimizer`` and a line in
``OPTIMIZERS``; the tests run every registered optimizer.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping

from embedrl.config import UserError
from embedrl.evolution.optimizers.base import Optimizer, pycma_popsize, run_seed

# The group's choices, in the order the docs and legends list them, and where each class
# lives: a name is imported when chosen, so checking ``es=cma`` loads neither EvoTorch
# (nor torch, which it needs) nor nevergrad.
OPTIMIZERS = {
    "cma": "pycma_es:CMA",
    "sep_cma": "pycma_es:SepCMA",
    "pgpe": "evotorch_es:PGPE",
    "cem": "evotorch_es:CEM",
    "oneplusone": "nevergrad_es:OnePlusOne",
    "ngopt": "nevergrad_es:NGOpt",
}
KINDS = tuple(OPTIMIZERS)


def optimizer_class(kind: str) -> type[Optimizer]:
    module, name = OPTIMIZERS[kind].split(":")
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)


def es_kind(es: Mapping | None) -> str:
    """``es.kind``; cma where a run folder was written before the group had a kind."""
    return "cma" if es is None else str(es.get("kind", "cma"))


def make_optimizer(es: Mapping) -> Optimizer:
    """The optimizer ``es`` (the ``es`` group of a composed config) asks for."""
    kind = es_kind(es)
    if kind not in KINDS:
        raise UserError(f"es.kind = {kind!r}: expected one of {', '.join(KINDS)} (choose with "
                        "es=...)")
    return optimizer_class(kind)(es)


__all__ = ["KINDS", "OPTIMIZERS", "Optimizer", "es_kind", "make_optimizer", "optimizer_class",
           "pycma_popsize", "run_seed"]
