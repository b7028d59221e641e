"""What every optimizer of the ``es`` group is: ``Optimizer`` and the seeds of its runs."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from embedrl.config import check_integer, check_number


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

    def __init__(self, es: Mapping):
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
