"""nevergrad's ask/tell optimizers: ``oneplusone`` and ``ngopt`` (its algorithm selector).

One nevergrad optimizer per run over an unbounded array that starts at x0 with mutation
sigma0, its ``random_state`` seeded from ``run_seed(seed, r)``: every draw of these two comes
from it (run r alone or beside others asks the same genomes; tested), and the optimizer pickles
with the checkpoint.  ``num_workers`` = the population: nevergrad is asked that many genomes,
then told them all, one generation at a time like the others.  ``budget`` is what NGOpt picks
its algorithm by; it is a fixed number in the YAML, not max_evals, so a run continued to a
larger max_evals goes on with the same algorithm.  nevergrad minimises: it is told -fitness.
"""

from __future__ import annotations

import numpy as np

from embedrl.config import check_integer
from embedrl.evolution.optimizers.base import Optimizer, run_seed


class _Nevergrad(Optimizer):
    registry_name = ""

    def check(self) -> None:
        budget = self.es.get("budget")
        if budget is not None:
            check_integer("es.budget", budget, low=1, what=" (or null: no budget)")

    def start(self, n: int, seed: int, runs: int) -> dict:
        # lazy: nevergrad comes with the optimizers extra
        import nevergrad as ng
        popsize = self.popsize(n)
        runs_ = []
        for r in range(runs):
            param = ng.p.Array(init=np.full(n, self.x0)).set_mutation(sigma=self.sigma0)
            param.random_state = np.random.RandomState(
                int(run_seed(seed, r).generate_state(1)[0]))
            budget = self.es.get("budget")
            runs_.append(ng.optimizers.registry[self.registry_name](
                parametrization=param, budget=None if budget is None else int(budget),
                num_workers=popsize))
        return {"optimizers": runs_, "asked": None, "popsize": popsize}

    def ask(self, state) -> np.ndarray:
        state["asked"] = [[opt.ask() for _ in range(state["popsize"])]
                          for opt in state["optimizers"]]
        return np.stack([[np.asarray(c.value, dtype=np.float64) for c in cands]
                         for cands in state["asked"]])

    def tell(self, state, genomes, fitness):
        for opt, cands, fit in zip(state["optimizers"], state["asked"], fitness, strict=True):
            for cand, f in zip(cands, fit, strict=True):
                opt.tell(cand, -float(f))
        state["asked"] = None
        state["spread"] = np.asarray(genomes).std(axis=1).mean(axis=1)
        return state

    def sigma(self, state) -> np.ndarray:
        """The spread of the last population told (nevergrad keeps no one step size for
        every algorithm): the mean over genes of the standard deviation over genomes."""
        spread = state.get("spread")
        return np.full(len(state["optimizers"]), np.nan) if spread is None else spread


class OnePlusOne(_Nevergrad):
    kind = "oneplusone"
    about = "(1+1)-ES with one-fifth rule, parallel (nevergrad OnePlusOne)"
    registry_name = "OnePlusOne"


class NGOpt(_Nevergrad):
    kind = "ngopt"
    about = "nevergrad's algorithm selector NGOpt"
    registry_name = "NGOpt"
