"""CMA-ES by pycma: ``cma`` (full covariance, the paper's) and ``sep_cma`` (diagonal).

One ``cma.CMAEvolutionStrategy`` per run: the state is the list of them, as checkpoints have
always held it, so a folder written before optimizers were a group resumes unchanged.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from embedrl.evolution.optimizers.base import Optimizer, run_seed


def import_pycma():
    """``cma``, imported without the ``scipy.stats`` that pycma loads at its top.

    pycma takes one function from scipy.stats, Kendall's tau, for the surrogate of its
    ``fmin_lq_surr`` (which embedrl does not call), and scipy.stats parses some 600 docstrings
    as it loads: 0.7 s of CPU in the start of every run that nothing else loads it for (an
    IBP.j run's).  Imported with scipy.stats blocked, pycma would fall back on a tau of its
    own; it gets scipy's instead, imported on its first call, so pycma computes what it
    always did (``ask`` and ``tell`` never call it).  Where scipy.stats is loaded already
    (scikit-learn's embeddings load it) or cma is, this is a plain import."""
    if "cma" not in sys.modules and "scipy.stats" not in sys.modules:
        sys.modules["scipy.stats"] = None       # a blocked module: its import is an ImportError
        try:
            # lazy: pycma (and matplotlib with it), loaded only by the runs that use it
            import cma.fitness_models
        finally:
            del sys.modules["scipy.stats"]      # a later import of scipy.stats is the real one
        cma.fitness_models._kendalltau = _scipy_kendalltau
    # lazy: as above
    import cma
    return cma


def _scipy_kendalltau(x, y):
    """scipy.stats.kendalltau, imported where pycma's surrogate first asks for it."""
    # lazy: scipy.stats, loaded only by a call (see import_pycma)
    from scipy.stats import kendalltau
    return kendalltau(x, y)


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
        cma = import_pycma()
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
