"""A run's state between generations: what the checkpoint holds and ``tell`` changes.

The loop (``loop.py``) makes one with ``RunState.start``, ``tell`` advances it a
generation, ``checkpoint.RunFolder.save`` writes it, and ``legacy.upgrade_state`` reads
the checkpoints of every earlier version into it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

UNRECORDED = "unrecorded"     # a best genome's embedding, in a checkpoint that kept none


def any_unrecorded(best_embeddings: list | None) -> bool:
    """Whether some run's best genome scored under an embedding its checkpoint did not keep."""
    return best_embeddings is not None and any(
        isinstance(e, str) and e == UNRECORDED for e in best_embeddings)


@dataclass
class RunState:
    """Every run's progress (``runs`` runs of one condition in lockstep).

    generation, evaluations : generations told so far, and evaluations per run
    csv_bytes : metrics.csv's length at this state (a resume cuts it back to it)
    fitness : every generation's fitness [runs, popsize] told so far (float64), or None
        for a run resumed from a folder written before fitness.npy existed
    strategies : the optimizer's own state (for pycma: one strategy per run)
    best_so_far, best_genome : each run's best fitness and its genome [n]
    provenance : rows of provenance.csv (which code evaluated which generations)
    embeddings : each run's embedding after online refits (None: all share the fitted one)
    best_embeddings : with online refits, each run's embedding when its best genome scored
        (an entry None: the fitted one; ``UNRECORDED``: a checkpoint older than this field)
    online_rows : rows of online.csv (how far each refit moved the images)
    """

    generation: int
    evaluations: int
    csv_bytes: int
    fitness: list | None
    strategies: object
    best_so_far: list[float]
    best_genome: list[np.ndarray]
    provenance: list[dict] = field(default_factory=list)
    embeddings: list | None = None
    best_embeddings: list | None = None
    online_rows: list[dict] = field(default_factory=list)

    @classmethod
    def start(cls, *, strategies, runs: int, n_params: int, x0: float) -> RunState:
        """Before the first generation: no fitness yet, every best genome at ``x0``."""
        return cls(generation=0, evaluations=0, csv_bytes=0, fitness=[],
                   strategies=strategies, best_so_far=[-math.inf] * runs,
                   best_genome=[np.full(n_params, float(x0))] * runs)

    def as_dict(self) -> dict:
        """The checkpoint's payload: a plain dict of the fields (no class of this module
        in the pickle, so that a checkpoint outlives the class's name)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
