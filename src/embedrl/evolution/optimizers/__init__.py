"""Optimizers of the flat genome (config group ``es``), one small interface over libraries.

    optimizer = make_optimizer(cfg.es)             # no work: the config only
    state = optimizer.start(n, seed, runs)         # run r draws from run_seed(seed, r)
    genomes = optimizer.ask(state)                 # [runs, popsize, n] float64
    state = optimizer.tell(state, genomes, fitness)   # fitness [runs, popsize], maximised

``state`` is whatever the library keeps (pycma's strategies, EvoTorch's state tuples,
nevergrad's optimizers) and pickles into the run's checkpoint.  ``ask`` is a deterministic
function of the seed and of what was told, for every optimizer here, so a folder with only
``fitness.npy`` resumes by replaying it (``loop.replay``; tested for each one).

The algorithms are the libraries' own; this package adapts them: pycma (``cma``,
``sep_cma``), EvoTorch's functional API (``pgpe``, ``cem``), nevergrad (``oneplusone``,
``ngopt``).  A new one is a class with the five methods below and a line in ``OPTIMIZERS``;
the tests run every registered optimizer.
"""

from __future__ import annotations

import math

import numpy as np
from omegaconf import DictConfig

from embedrl.config import UserError, check_integer, check_number


def run_seed(seed: int, run: int) -> np.random.SeedSequence:
    """Run ``run`` of ``seed``: the run-th child of ``SeedSequence(seed)``.  Every (seed,
    run) pair has a stream of its own (``seed + run`` made run 1 of seed 0 run 0 of seed 1)."""
    return np.random.SeedSequence(seed, spawn_key=(run,))


def pycma_popsize(n: int) -> int:
    """pycma's default population, 4 + floor(3 ln n): the default of every optimizer here,
    so that each spends its evaluations in generations of the same size."""
    return 4 + int(3 * math.log(n))


class Optimizer:
    """``runs`` independent runs of one optimizer over genomes of ``n`` numbers.

    Subclasses set ``kind`` and ``about`` and implement ``start``, ``ask``, ``tell`` and
    ``sigma``; ``__init__`` stores the config and checks it (a UserError naming the key)."""

    kind = ""
    about = ""

    def __init__(self, es: DictConfig):
        self.es = es
        self.x0 = check_number("es.x0", es.get("x0"))
        self.sigma0 = check_number("es.sigma0", es.get("sigma0"), low=0)
        popsize = es.get("popsize")
        if popsize is not None:
            check_integer("es.popsize", popsize, low=2, what=" (or null: pycma's default)")
        self.check()

    def check(self) -> None:
        """The optimizer's own keys (beyond x0, sigma0, popsize)."""

    def popsize(self, n: int) -> int:
        """Genomes asked per run and generation."""
        popsize = self.es.get("popsize")
        return pycma_popsize(n) if popsize is None else int(popsize)

    def start(self, n: int, seed: int, runs: int):
        """The state of ``runs`` runs over genomes of ``n`` numbers, run r seeded from
        ``run_seed(seed, r)``; picklable (a checkpoint holds it)."""
        raise NotImplementedError

    def ask(self, state) -> np.ndarray:
        """[runs, popsize, n] float64: every run's next population."""
        raise NotImplementedError

    def tell(self, state, genomes: np.ndarray, fitness: np.ndarray):
        """The fitness [runs, popsize] of ``genomes`` (as asked), maximised; the next state."""
        raise NotImplementedError

    def sigma(self, state) -> np.ndarray:
        """[runs]: each run's step size (metrics.csv's ``sigma`` column)."""
        raise NotImplementedError


def _registry() -> dict[str, type[Optimizer]]:
    from embedrl.evolution.optimizers.evotorch_es import CEM, PGPE
    from embedrl.evolution.optimizers.nevergrad_es import NGOpt, OnePlusOne
    from embedrl.evolution.optimizers.pycma_es import CMA, SepCMA
    return {cls.kind: cls for cls in (CMA, SepCMA, PGPE, CEM, OnePlusOne, NGOpt)}


# the group's choices, in the order the docs and legends list them
KINDS = ("cma", "sep_cma", "pgpe", "cem", "oneplusone", "ngopt")


def es_kind(es: DictConfig | dict | None) -> str:
    """``es.kind``; cma where a run folder was written before the group had a kind."""
    return "cma" if es is None else str(es.get("kind", "cma"))


def make_optimizer(es: DictConfig) -> Optimizer:
    """The optimizer ``es`` (the ``es`` group of a composed config) asks for."""
    kind = es_kind(es)
    if kind not in KINDS:
        raise UserError(f"es.kind = {kind!r}: expected one of {', '.join(KINDS)} (choose with "
                        "es=...)")
    return _registry()[kind](es)
