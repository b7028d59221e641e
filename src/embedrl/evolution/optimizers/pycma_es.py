"""CMA-ES by pycma: ``cma`` (full covariance, the paper's) and ``sep_cma`` (diagonal).

One ``cma.CMAEvolutionStrategy`` per run: the state is the list of them, as checkpoints have
always held it, so a folder written before optimizers were a group resumes unchanged.
"""

from __future__ import annotations

import math

import numpy as np

from embedrl.evolution.optimizers.base import Optimizer, run_seed


class SeededNormal:
    """pycma's ``randn`` option with a generator of its own: pycma otherwise draws from
    numpy's global state, which runs in lockstep would share.  Pickled with the strategy,
    so a resumed run continues the same stream."""

    def __init__(self, seed: np.random.SeedSequence):
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape):
        return self.rng.standard_normal(shape)


class CMA(Optimizer):
    kind = "cma"
    about = "CMA-ES, full covariance (pycma)"
    extra_options: dict = {}

    def start(self, n: int, seed: int, runs: int) -> list:
        return [self.strategy(n, seed, r) for r in range(runs)]

    def strategy(self, n: int, seed: int, run: int):
        """Run ``run``'s ``cma.CMAEvolutionStrategy``."""
        # imported here, not above: checking a command line need not load pycma (2 s)
        # lazy: cma, loaded only here
        import cma

        stream = run_seed(seed, run)
        # pycma's own ``seed`` (it seeds numpy's global state with it) from the same stream
        opts = {"seed": int(stream.generate_state(1)[0]), "randn": SeededNormal(stream),
                "verbose": -9, "verb_log": 0, "verb_disp": 0, "maxiter": math.inf,
                "tolfun": 0, "tolx": 0, "tolfunhist": 0, "tolstagnation": math.inf,
                "tolflatfitness": math.inf, **self.extra_options}
        if self.es.get("popsize"):
            opts["popsize"] = int(self.es["popsize"])
        return cma.CMAEvolutionStrategy([self.x0] * n, self.sigma0, opts)

    def ask(self, state) -> np.ndarray:
        return np.stack([np.array(es.ask()) for es in state])

    def tell(self, state, genomes, fitness):
        for r, es in enumerate(state):
            es.tell(list(genomes[r]), list(-fitness[r]))           # pycma minimises
        return state

    def sigma(self, state) -> np.ndarray:
        return np.array([es.sigma for es in state])


class SepCMA(CMA):
    """pycma's ``CMA_diagonal``: the covariance kept diagonal throughout (sep-CMA-ES), so an
    update costs O(n) instead of O(n^2) and its learning rates are the faster diagonal ones."""

    kind = "sep_cma"
    about = "CMA-ES, diagonal covariance (pycma's CMA_diagonal)"
    extra_options = {"CMA_diagonal": True}
