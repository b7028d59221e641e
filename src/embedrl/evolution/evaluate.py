"""One fitness evaluation = five examinations from the arena's start poses, summed (paper V-C).

Every genome of every run is evaluated in ONE simulator batch: robot ``b`` carries genome
``b // S`` from start pose ``b % S`` (S = 5 starts).  Two loops run the batch:

- ``reference``: ``sim.run_episodes`` with the embedding's ``transform`` and the policy as
  torch calls, only for the robots whose sensors fire.  Readable; any embedding, any device.
- ``fast``: ``evolution.fast``, the same rules in compiled kernels with an exact incremental
  neighbour search (CPU; identity and line-projection embeddings).

``auto`` (the default) takes ``fast`` where it applies and ``reference`` elsewhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from embedrl.config import UserError
from embedrl.embedding import Embedding
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation
from embedrl.sim import Arena, Episodes, Physics, run_episodes
from embedrl.sim.faults import Faults, episode_key

ENGINES = ("auto", "fast", "reference")


def check_engine(cfg, embedding: Embedding | None, allocation: bool) -> None:
    """The ``engine`` group checked against what it will run (``embedding``: the built, not
    fitted, embedding; None with ``allocation``); a UserError names a bad value."""
    from embedrl.config import UserError, check_integer, check_number
    from embedrl.evolution.laps import MODES
    kind, cached = cfg.engine.get("kind"), cfg.engine.get("cached")
    if kind not in ENGINES:
        raise UserError(f"engine.kind = {kind!r}: expected one of {', '.join(ENGINES)}")
    check_integer("engine.cached", cached, low=2)
    laps, margin = cfg.engine.get("laps", "skip"), cfg.engine.get("lap_fire_margin", 0.01)
    if laps not in MODES:
        raise UserError(f"engine.laps = {laps!r}: expected one of {', '.join(MODES)}")
    max_range = float(cfg.sim.max_range) if "sim" in cfg else 1.5
    check_number("engine.lap_fire_margin", margin, low=0, open_low=False, high=max_range,
                 what=" (metres inside the sonar range, sim.max_range)")
    if embedding is not None or allocation:
        resolve_engine(kind, embedding, cfg.get("device", "cpu"))  # fast where it cannot serve


def engine_options(engine) -> dict:
    """``evaluate``'s keywords from a config's ``engine`` node (or dict): the loop, its K,
    and lap skipping (a folder written before ``engine.laps`` existed: skipping on, as
    today's default; what its recorded generations were is in its fitness record)."""
    return {"engine": str(engine.get("kind", "auto")), "cached": int(engine.get("cached", 64)),
            "laps": str(engine.get("laps", "skip")),
            "lap_fire_margin": float(engine.get("lap_fire_margin", 0.01))}


@dataclass
class Evaluation:
    """One call of ``evaluate``: each genome's fitness, its episodes, and the loop that ran."""

    fitness: torch.Tensor     # [G] sum of the five evaluations (float64)
    reached: torch.Tensor     # [G, S] bool
    episodes: Episodes        # per robot, [G * S]
    engine: str = "reference"  # the loop that ran
    search: object = None     # fast.SearchStats of the fast loop (None otherwise)


def resolve_engine(engine: str, embedding: Embedding | None, device) -> str:
    """``fast`` or ``reference``: what ``engine`` means for this embedding (None: the raw
    readings, as an ``Allocation`` policy takes them) and device."""
    from embedrl.evolution.fast import supports
    if engine not in ENGINES:
        raise UserError(f"engine.kind = {engine!r}: expected one of {', '.join(ENGINES)}")
    ok = supports(embedding, torch.device(device))
    if engine == "fast" and not ok and embedding is None:
        raise UserError(f"engine.kind = fast does not run on {device}; use engine.kind=auto "
                         "or reference")
    if engine == "fast" and not ok:
        raise UserError(f"engine.kind = fast does not serve {type(embedding).__name__} "
                         f"(projection={embedding.projection}, neighbors={embedding.neighbors})"
                         f" on {device}; use engine.kind=auto or reference")
    return "fast" if engine == "fast" or (engine == "auto" and ok) else "reference"


def evaluate(genomes: torch.Tensor, arena: Arena, sensors: int, embedding: Embedding | None,
             policy: IBP | Allocation, physics: Physics, record: bool = False,
             engine: str = "auto", cached: int = 64, timing: dict | None = None,
             faults: Faults | None = None, fault_keys: torch.Tensor | None = None,
             laps: str = "skip", lap_fire_margin: float = 0.01) -> Evaluation:
    """Fitness of ``genomes`` [G, n_params] (on the simulation's device).

    ``record`` keeps every pose (for pictures); ``cached`` is the fast loop's K
    (neighbours kept per robot) and ``laps`` its lap skipping (``laps.py``; ``off``: every
    step sensed); ``timing`` collects the fast loop's split (``bench``);
    ``faults`` with ``fault_keys`` [G * S] (``fault_keys``) the sonar faults.  An
    ``Allocation`` policy takes the raw readings of its genomes' own sensor directions
    (``embedding`` None, ``sensors`` its k)."""
    starts = arena.starts.to(genomes.device)
    S = starts.shape[0]
    G = genomes.shape[0]
    robot_starts = starts.repeat(G, 1)
    owner = torch.arange(G * S, device=genomes.device) // S
    directions = None
    if isinstance(policy, Allocation):
        embedding, sensors = None, policy.k
        directions = policy.directions(genomes)[owner]                  # [G * S, k]
    engine = resolve_engine(engine, embedding, genomes.device)
    search = None
    if engine == "fast":
        from embedrl.evolution.fast import run_episodes_fast
        episodes, search = run_episodes_fast(arena, sensors, robot_starts, genomes, owner,
                                             policy, embedding, physics, cached, record,
                                             directions, timing, faults, fault_keys, laps,
                                             lap_fire_margin)
    else:
        def act(robots: torch.Tensor, sonar: torch.Tensor) -> torch.Tensor:
            y = sonar if embedding is None else embedding.transform(sonar)
            return policy.act_per_robot(genomes, owner[robots], y)

        episodes = run_episodes(arena, sensors, robot_starts, act, physics, record=record,
                                directions=directions, faults=faults, fault_keys=fault_keys)
    fitness = episodes.reward.double().view(G, S).sum(dim=1)
    return Evaluation(fitness.cpu(), episodes.reached.view(G, S).cpu(), episodes, engine,
                      search)


def fault_keys(seed: int, generation: int, runs: int, popsize: int, starts: int,
               device="cpu") -> torch.Tensor:
    """[runs * popsize * starts] the episode keys of a generation's batch (robot b: genome
    b // starts of the flat population, run genome // popsize): the faults of an episode
    depend on its indices only."""
    b = torch.arange(runs * popsize * starts, device=device)
    genome = b // starts
    return episode_key(seed, genome // popsize, generation, genome % popsize, b % starts)
