"""PGPE and the cross-entropy method, from EvoTorch's functional API.

EvoTorch's functional states batch over leading dimensions, but its ``ask`` draws from
torch's global generator: a batched ask would make run r's noise depend on how many runs
there are.  Each run keeps a state tuple of its own and a torch generator state of its own
(seeded from ``run_seed(seed, r)``), restored around its ask under ``fork_rng``, so run r
of a seed is the same run whatever ``runs`` is, as with pycma; the caller's generator is
left alone.  The states are float64 on the CPU (the genomes the loop hands to the simulator
are float64 from every optimizer); what costs is the simulation, not these few ops.
"""

from __future__ import annotations

import importlib
import math
import sys

import numpy as np
import torch

from embedrl.config import UserError, check_number
from embedrl.evolution.optimizers.base import Optimizer, run_seed

# EvoTorch's own loggers import these at its import when they are installed (embedrl's
# logger extras install mlflow and wandb): 1.5 to 3 s a process for loggers never used here.
_LOGGER_MODULES = ("mlflow", "wandb", "neptune", "sacred")


def _functional():
    """``evotorch.algorithms.functional``, imported without EvoTorch's logger back-ends
    (imported here, not above: checking a command line need not load EvoTorch)."""
    blocked = [] if "evotorch" in sys.modules else [m for m in _LOGGER_MODULES
                                                     if m not in sys.modules]
    sys.modules.update(dict.fromkeys(blocked))           # None: "import mlflow" fails
    try:
        return importlib.import_module("evotorch.algorithms.functional")
    finally:
        for m in blocked:
            if m in sys.modules and sys.modules[m] is None:
                del sys.modules[m]


def _torch_seed(seed: int, run: int) -> int:
    return int(run_seed(seed, run).generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


class _Functional(Optimizer):
    """A run = (EvoTorch state tuple, torch RNG state)."""

    def new_state(self, center: torch.Tensor):
        raise NotImplementedError

    def start(self, n: int, seed: int, runs: int) -> dict:
        states, rngs = [], []
        for r in range(runs):
            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(_torch_seed(seed, r))
                rngs.append(torch.get_rng_state())
            states.append(self.new_state(torch.full((n,), self.x0, dtype=torch.float64)))
        return {"states": states, "rng": rngs, "popsize": self.popsize(n)}

    def ask(self, state) -> np.ndarray:
        out = []
        for r, st in enumerate(state["states"]):
            with torch.random.fork_rng(devices=[]):
                torch.set_rng_state(state["rng"][r])
                out.append(self.ask_one(st, state["popsize"]).numpy())
                state["rng"][r] = torch.get_rng_state()
        return np.stack(out)

    def tell(self, state, genomes, fitness):
        state["states"] = [
            self.tell_one(st, torch.as_tensor(genomes[r]), torch.as_tensor(
                np.asarray(fitness[r], dtype=np.float64)))
            for r, st in enumerate(state["states"])]
        return state

    def sigma(self, state) -> np.ndarray:
        return np.array([float(st.stdev.mean()) for st in state["states"]])


class PGPE(_Functional):
    """PGPE with ClipUp (EvoTorch's defaults: symmetric sampling, centred ranking).

    ``center_learning_rate`` and ``max_speed`` null: ClipUp's rule of thumb (Toklu et al.
    2020), max_speed = radius / 15 and center_learning_rate = max_speed / 2, with the radius
    of the first distribution, sigma0 * sqrt(n)."""

    kind = "pgpe"
    about = "PGPE with ClipUp (EvoTorch)"

    def check(self) -> None:
        for key in ("center_learning_rate", "max_speed"):
            if self.es.get(key) is not None:
                check_number(f"es.{key}", self.es.get(key), low=0, what=" (or null)")
        check_number("es.stdev_learning_rate", self.es.get("stdev_learning_rate"), low=0)
        check_number("es.stdev_max_change", self.es.get("stdev_max_change"), low=0)
        popsize = self.es.get("popsize")
        if popsize is not None and popsize % 2:
            raise UserError(f"es.popsize = {popsize}: expected an even number (PGPE samples "
                            "in pairs, x + e and x - e), or null")

    def popsize(self, n: int) -> int:
        popsize = super().popsize(n)
        return popsize + popsize % 2                     # pycma's default, made even

    def new_state(self, center):
        pgpe = _functional().pgpe
        n = center.shape[-1]
        max_speed = self.es.get("max_speed") or self.sigma0 * math.sqrt(n) / 15
        lr = self.es.get("center_learning_rate") or max_speed / 2
        return pgpe(center_init=center, center_learning_rate=float(lr),
                    stdev_learning_rate=float(self.es["stdev_learning_rate"]),
                    objective_sense="max", optimizer="clipup",
                    optimizer_config={"max_speed": float(max_speed)},
                    stdev_init=self.sigma0,
                    stdev_max_change=float(self.es["stdev_max_change"]))

    def ask_one(self, st, popsize):
        return _functional().pgpe_ask(st, popsize=popsize)

    def tell_one(self, st, genomes, fitness):
        return _functional().pgpe_tell(st, genomes, fitness)


class CEM(_Functional):
    """The cross-entropy method (EvoTorch): the next distribution is fitted to the best
    ``parenthood_ratio`` of the population."""

    kind = "cem"
    about = "cross-entropy method (EvoTorch)"

    def check(self) -> None:
        check_number("es.parenthood_ratio", self.es.get("parenthood_ratio"), low=0, high=1,
                     what=" (the share of the population the next distribution is fitted to)")
        if self.es.get("stdev_max_change") is not None:
            check_number("es.stdev_max_change", self.es.get("stdev_max_change"), low=0,
                         what=" (or null)")

    def new_state(self, center):
        cem = _functional().cem
        change = self.es.get("stdev_max_change")
        return cem(center_init=center, parenthood_ratio=float(self.es["parenthood_ratio"]),
                   objective_sense="max", stdev_init=self.sigma0,
                   stdev_max_change=None if change is None else float(change))

    def ask_one(self, st, popsize):
        return _functional().cem_ask(st, popsize=popsize)

    def tell_one(self, st, genomes, fitness):
        return _functional().cem_tell(st, genomes, fitness)
