"""Online embedding (the paper's future work, section VII; issue 10): refit each run's
embedding during evolution on what its robots actually see.

Every ``online.every`` generations, for each run: ``online.fresh`` readings are drawn from
the poses its robots passed through in the generation just evaluated (firing readings
only), they replace the oldest of the run's training readings (the set stays at n_d), and
the embedding is refitted.  With ``online=align`` the new images are then mapped onto the
old ones by the similarity transform fitted on the readings both sets share
(``embedding/align.py``), so that an instance position in a genome keeps pointing at the
same situations; ``online=raw`` keeps the new images as they come (the control).

Each run gets its own embedding at its first refit (the runs stay independent); every
refit is seeded from ``(seed, run, generation)``, so a resumed run refits identically.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch

from embedrl.embedding import Embedding
from embedrl.embedding.align import fit_similarity, mean_distance
from embedrl.sim import Arena, Physics, cast_sonar

ONLINE_COLUMNS = ["run", "generation", "fresh", "moved_before", "moved_after", "scale"]


@dataclass
class Refit:
    embedding: Embedding
    row: dict               # one row of online.csv


def refit_stream(seed: int, run: int, generation: int, part: int) -> np.random.SeedSequence:
    """The streams of run ``run``'s refit after ``generation``: part 0 draws the readings,
    part 1 seeds the fit (apart from every run's CMA-ES stream, spawn key ``(run,)``)."""
    return np.random.SeedSequence(seed, spawn_key=(run, generation, part))


def sample_readings(trajectory: torch.Tensor, steps: torch.Tensor, arena: Arena, sensors: int,
                    physics: Physics, count: int, rng: np.random.Generator) -> torch.Tensor:
    """``count`` firing readings [<= count, sensors] in [0, 1] from the poses the robots
    passed: trajectory [T + 1, B, 3] (poses held after an episode ends), steps [B]."""
    steps = steps.cpu().numpy()
    robots = np.repeat(np.arange(len(steps)), steps)             # one entry per robot-step
    times = np.concatenate([np.arange(n) for n in steps]) if len(steps) else robots
    found, arena = [], arena.to("cpu")
    for _ in range(8):          # most passed poses fire; a few draws collect enough
        pick = rng.choice(len(robots), size=min(4 * count, len(robots)), replace=False)
        pose = trajectory[torch.from_numpy(times[pick]), torch.from_numpy(robots[pick])].cpu()
        seen = cast_sonar(arena, pose[:, :2], pose[:, 2], sensors, physics.radius,
                          physics.max_range)
        found.append(seen[(seen < physics.max_range).any(dim=1)] / physics.max_range)
        if sum(len(f) for f in found) >= count:
            break
    return torch.cat(found)[:count].float()


def refit(embedding: Embedding, fresh: torch.Tensor, mode: str, stream: np.random.SeedSequence
          ) -> Refit:
    """The embedding refitted on its training readings with ``fresh`` [f, D] replacing the
    oldest f; with ``mode == "align"`` its images mapped onto the old ones."""
    f = fresh.shape[0]
    X_old, Y_old = embedding.X_, embedding.Y_.double().numpy()
    X_new = torch.cat((X_old[f:], fresh.to(X_old.dtype)))
    new = copy.copy(embedding)
    for name in [k for k in vars(new) if k.endswith("_") or k == "_on_device"]:
        delattr(new, name)                        # an unfitted copy with the same parameters
    state = np.random.get_state()                 # arpack's start vector draws from it
    np.random.seed(stream.generate_state(1)[0])
    try:
        new.fit(X_new)
    finally:
        np.random.set_state(state)
    new.__dict__.pop("estimator_", None)          # large (the graph); the line projection
    Y_new = new.Y_.double().numpy()               # needs only X_ and Y_
    shared_old, shared_new = Y_old[f:], Y_new[: len(Y_new) - f]
    before = mean_distance(shared_new, shared_old)
    scale = 1.0
    if mode == "align":
        sim = fit_similarity(shared_new, shared_old)
        Y_new, scale = sim.apply(Y_new), sim.scale
        new.Y_ = torch.from_numpy(Y_new).float()
    after = mean_distance(new.Y_.double().numpy()[: len(Y_new) - f], shared_old)
    return Refit(new, {"fresh": f, "moved_before": before, "moved_after": after,
                       "scale": scale})
