"""One fitness evaluation = five examinations from the arena's start poses, summed (paper V-C).

Every genome of every run is evaluated in ONE simulator batch: robot ``b`` carries genome
``b // S`` from start pose ``b % S`` (S = 5 starts).  Two loops run the batch:

- ``reference``: ``sim.run_episodes`` with the embedding's ``transform`` and the policy as
  torch calls, only for the robots whose sensors fire.  Readable; any embedding, any device.
- ``fast``: ``evolution.numba_backend``, the same rules in compiled kernels with an exact
  incremental neighbour search (CPU; identity and line-projection embeddings).

``auto`` (the default) takes ``fast`` where it applies and ``reference`` elsewhere; the
settings travel in one ``engine.Engine``.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from embedrl.embedding import Embedding
from embedrl.evolution.engine import Engine, choose_loop
from embedrl.evolution.numba_backend.episodes import run_episodes_fast
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation
from embedrl.sim import Arena, Episodes, Physics, run_episodes
from embedrl.sim.fault_draws import episode_key
from embedrl.sim.faults import Faults


@dataclass
class Evaluation:
    """One call of ``evaluate``: each genome's fitness, its episodes, and the loop that ran."""

    fitness: torch.Tensor     # [G] sum of the five evaluations (float64)
    reached: torch.Tensor     # [G, S] bool
    episodes: Episodes        # per robot, [G * S]
    engine: str = "reference"  # the loop that ran
    search: object = None     # fast.SearchStats of the fast loop (None otherwise)


def evaluate(genomes: torch.Tensor, *, arena: Arena, sensors: int,
             embedding: Embedding | None, policy: IBP | Allocation, physics: Physics,
             engine: Engine | None = None, record: bool = False, faults: Faults | None = None,
             fault_keys: torch.Tensor | None = None, timing: dict | None = None) -> Evaluation:
    """Fitness of ``genomes`` [G, n_params] (on the simulation's device).

    ``engine`` (default ``Engine()``) picks the loop and sets the fast loop's search and lap
    skipping; ``record`` keeps every pose (for pictures); ``timing`` collects the fast loop's
    split (``bench``); ``faults`` with ``fault_keys`` [G * S] (``fault_keys``) the sonar
    faults.  An ``Allocation`` policy takes the raw readings of its genomes' own sensor
    directions (``embedding`` None, ``sensors`` its k)."""
    engine = engine or Engine()
    starts = arena.starts.to(genomes.device)
    S = starts.shape[0]
    G = genomes.shape[0]
    robot_starts = starts.repeat(G, 1)
    owner = torch.arange(G * S, device=genomes.device) // S
    directions = None
    if isinstance(policy, Allocation):
        embedding, sensors = None, policy.k
        directions = policy.directions(genomes)[owner]                  # [G * S, k]
    loop = choose_loop(engine, embedding, genomes.device)
    search = None
    if loop == "fast":
        episodes, search = run_episodes_fast(
            robot_starts, genomes, owner, arena=arena, n_sensors=sensors, policy=policy,
            embedding=embedding, physics=physics, engine=engine, record=record,
            directions=directions, faults=faults, fault_keys=fault_keys, timing=timing)
    else:
        def act(robots: torch.Tensor, sonar: torch.Tensor) -> torch.Tensor:
            y = sonar if embedding is None else embedding.transform(sonar)
            return policy.act_per_robot(genomes, owner[robots], y)

        episodes = run_episodes(robot_starts, act, arena=arena, n_sensors=sensors,
                                physics=physics, record=record, directions=directions,
                                faults=faults, fault_keys=fault_keys)
    fitness = episodes.reward.double().view(G, S).sum(dim=1)
    return Evaluation(fitness.cpu(), episodes.reached.view(G, S).cpu(), episodes, loop,
                      search)


def fault_keys(seed: int, generation: int, runs: int, popsize: int, starts: int,
               device="cpu") -> torch.Tensor:
    """[runs * popsize * starts] the episode keys of a generation's batch (robot b: genome
    b // starts of the flat population, run genome // popsize): the faults of an episode
    depend on its indices only."""
    b = torch.arange(runs * popsize * starts, device=device)
    genome = b // starts
    return episode_key(seed, genome // popsize, generation, genome % popsize, b % starts)
