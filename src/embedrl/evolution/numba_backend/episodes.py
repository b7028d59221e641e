"""The fast episode loop: simulator step, translation and policy fused in compiled kernels.

``sim.world.run_episodes`` is the readable reference: each step issues some 40 small
torch ops, and in the long tail of a generation (a few robots that circle near a wall for
10,000 steps) that fixed cost is most of the time.  Here a step is one compiled kernel
over the running robots (numba; move and test, then sonar, translation and action), plus,
for the few robots whose kept neighbours no longer certify the translation's answer, one
float32 GEMM over all training readings and a second kernel.  The neighbour search is
incremental and exact (``incremental.py``).  Why not one compiled loop per
robot's whole episode (no steps at all): a robot's full scan alone is then a GEMV that
streams all training readings (~30 us here), while batched over the step's robots the
GEMM reuses them (~3 us a robot).

The rules are SPEC's, written in the same float32 operations as the reference where a
decision depends on them (motion, bump, goal, the sonar's slab test, the policy's
distances).  Where this path computes more exactly it says so: ray directions are
``cos(h + o)`` by rotation in float64 (the reference rounds ``h + o`` to float32 first),
and the translation's nearest pair and ``alpha`` are exact in float64
(``incremental.py``); the reference ranks by a float32 GEMM.  So an episode
whose reading sits on a decision edge can end a few steps apart; tests count how often.

The kernels live in ``kernels.py`` (a step reads move, sense, act; the state travels in
named bundles, ``robot.World``, ``robot.Robots``, ``kernels.Policy``,
``search.Search``, ``kernels.FaultDraws``, ``laps.Laps``); lap skipping
(``engine.laps``, ``laps.py``) moves a robot that is back where it was a whole lap ago, at
one action all the way, through the rest of its episode without sensing.  Here:
``run_episodes_fast`` checks its input, ``_bundles`` builds the state, ``_run`` steps it to
the end, ``_outcome`` reads the episodes and the search's statistics off it.

Which embeddings it serves: identity, and any embedding whose ``transform`` is the base
class's line projection with exact neighbours (Isomap, Kernel PCA, the plugins that write
only ``_embed``); and raw readings from each robot's own sensor directions (an evolved
``Allocation``).  Others (``projection=native``, ``neighbors=approx``, a ``transform`` of
its own) and CUDA go to the reference loop: ``supports`` says which.
"""

from __future__ import annotations

import math
import time
import weakref
from dataclasses import dataclass

import numba
import numpy as np
import torch

from embedrl.config import UserError
from embedrl.embedding import Embedding
from embedrl.evolution.engine import Engine, reads_raw, supports
from embedrl.evolution.numba_backend import kernels
from embedrl.evolution.numba_backend.incremental import AnchorSets, CentredScores, DistinctReadings
from embedrl.evolution.numba_backend.kernels import (
    FaultDraws,
    Policy,
    make_fault_draws,
    make_policy,
)
from embedrl.evolution.numba_backend.laps import Laps, make_laps
from embedrl.evolution.numba_backend.robot import (
    ADOPTED,
    ANSWERED,
    BRUTE,
    REWOUND,
    SENSING,
    SKIPPED,
    Robots,
    World,
    make_robots,
    make_world,
)
from embedrl.evolution.numba_backend.search import Search, make_search
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation
from embedrl.sim import Arena, Episodes, Physics
from embedrl.sim.faults import Faults
from embedrl.sim.sonar import rect_distance, sensor_offsets
from embedrl.sim.world import evaluation

F32 = np.float32


@dataclass
class SearchStats:
    """How the incremental neighbour search fared (sensing robot-steps, and how many of
    them the kept neighbours answered: the rest paid a full scan), and how many robot-steps
    lap skipping moved without sensing."""

    queries: int = 0
    hits: int = 0
    brute: int = 0      # scans whose certificate failed too: answered by brute force
    adopted: int = 0    # hits answered by the kept set of the nearest training reading
    skipped: int = 0    # robot-steps moved without sensing (laps.py)
    skipped_episodes: int = 0
    rewound: int = 0    # skips undone: the episode's last lap disagreed (laps.py)
    touched: tuple = ()  # the robots whose episode a skip moved or a rewind undid

    @property
    def hit_rate(self) -> float:
        return self.hits / self.queries if self.queries else math.nan


_SEARCHES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _operands(embedding: Embedding | None, n_sensors: int, cached: int):
    """(X, Y, distinct readings, their scan's operands, their anchor sets) of an embedding,
    built once per fitted embedding and K (the anchor sets are a scan per training reading);
    identity: a one-row placeholder and no scan (None, None)."""
    if reads_raw(embedding):
        X = np.zeros((1, n_sensors), F32)
        return X, X, DistinctReadings(X), None, None
    key = (embedding.X_, embedding.Y_, cached)    # a refit replaces X_ and Y_
    built = _SEARCHES.get(embedding)
    if built is None or built[0][0] is not key[0] or built[0][1] is not key[1] \
            or built[0][2] != cached:
        X = np.ascontiguousarray(embedding.X_.numpy(), dtype=F32)
        Y = np.ascontiguousarray(embedding.Y_.numpy(), dtype=F32)
        distinct = DistinctReadings(X)        # the search runs over the distinct readings
        scores = CentredScores(torch.from_numpy(distinct.X))
        anchors = AnchorSets(distinct.X, scores, min(cached, distinct.X.shape[0]))
        built = (key, (X, Y, distinct, scores, anchors))
        _SEARCHES[embedding] = built
    return built[1]


def world_of(arena: Arena, physics: Physics, offsets: np.ndarray) -> World:
    """The kernels' ``World``: ``arena`` and ``physics`` with the sensors at ``offsets``
    [1 or B, N] (radians from the heading, float64)."""
    return make_world(rects=arena.rects.cpu().numpy(), goal_x=arena.goal_x, physics=physics,
                      offsets=offsets)


@dataclass
class _Bundles:
    """One batch's state: the kernels' bundles and the scan's GEMM operands (aug_t views
    search.aug; scores_t is written by the GEMM and read by ``scan_and_act``)."""

    world: World
    robots: Robots
    policy: Policy
    search: Search
    faults: FaultDraws
    laps: Laps
    aug_t: torch.Tensor
    scan_t: torch.Tensor | None
    scores_t: torch.Tensor


def run_episodes_fast(starts: torch.Tensor, genomes: torch.Tensor, owner: torch.Tensor, *,
                      arena: Arena, n_sensors: int, policy: IBP | Allocation,
                      embedding: Embedding | None, physics: Physics | None = None,
                      engine: Engine | None = None, record: bool = False,
                      directions: torch.Tensor | None = None, faults: Faults | None = None,
                      fault_keys: torch.Tensor | None = None, timing: dict | None = None
                      ) -> tuple[Episodes, SearchStats]:
    """``run_episodes`` for robots driven by IBP genomes through ``embedding``.

    Parameters
    ----------
    starts : Tensor [B, 3] float32 (CPU)
    genomes : Tensor [G, n_params]
    owner : Tensor [B] int64
        Robot b acts with genome ``owner[b]``.
    engine : Engine, optional
        Its ``cached`` is the incremental search's K (neighbours kept per robot), its
        ``laps`` and ``lap_fire_margin`` the lap skipping (``laps.py``; never under faults
        or with ``record``).  Default: ``Engine()``.
    record : bool
        Keep every pose, [T+1, B, 3] with ended robots held (for pictures of a few robots).
    directions : Tensor [B, n_sensors], optional
        Each robot's own sensor angles from its heading (an ``Allocation`` policy's);
        ``embedding`` is then None (the raw readings are the policy's input).
    faults, fault_keys : Faults and Tensor [B] int64, optional
        Sonar faults drawn from each episode's key (``sim.faults``; the same draws as
        ``run_episodes``).
    timing : dict, optional
        Adds the seconds spent in the step kernel, the scans' GEMM and the scan kernel
        (keys ``step``, ``gemm``, ``scan``; the rest of the loop is Python), and the scans'
        count (``scans``), for ``bench evolve --after``.

    Returns the same ``Episodes`` (reward, steps, reached, bumped, final_pose, robot_steps)
    and the neighbour search's statistics.
    """
    physics = physics or Physics()
    engine = engine or Engine()
    if not supports(embedding, starts.device):
        raise UserError(f"the fast loop does not serve {type(embedding).__name__} on "
                         f"{starts.device}; use the reference loop")
    fire_margin = engine.fire_margin(physics.max_range)
    B = starts.shape[0]
    if directions is None:
        offsets = sensor_offsets(n_sensors, dtype=torch.float32).double().numpy()[None, :]
    else:
        offsets = np.ascontiguousarray(directions.detach().cpu().numpy(), dtype=np.float64)
        if offsets.shape != (B, n_sensors):
            raise ValueError(f"directions of shape {list(offsets.shape)}: expected "
                             f"[{B}, {n_sensors}]")
    if isinstance(policy, Allocation):        # the kernels see the IBP part of each genome
        genomes = policy.ibp_genomes(genomes)
    state = _bundles(arena=arena, physics=physics, offsets=offsets, starts=starts,
                     genomes=genomes, owner=owner, policy=policy, embedding=embedding,
                     cached=engine.cached, faults=faults, fault_keys=fault_keys,
                     laps=engine.laps == "skip" and not record, fire_margin=fire_margin)
    trajectory = _run(state, physics.max_steps, record, timing)
    return _outcome(state, arena, trajectory, identity=state.policy.identity)


def _bundles(*, arena, physics, offsets, starts, genomes, owner, policy, embedding, cached,
             faults, fault_keys, laps, fire_margin) -> _Bundles:
    """The kernels' state for the batch (``laps``: skipping asked for; never under faults)."""
    B, n_sensors = starts.shape[0], offsets.shape[1]
    identity = reads_raw(embedding)
    X, Y, distinct, scores, anchors = _operands(embedding, n_sensors, cached)
    if policy.state_dim != Y.shape[1]:
        raise ValueError(f"policy.state_dim = {policy.state_dim} but the embedding gives "
                         f"{Y.shape[1]} dims")
    world = world_of(arena, physics, offsets)
    pose = np.ascontiguousarray(starts.cpu().numpy(), dtype=F32).copy()
    robots = make_robots(pose=pose, n_rects=world.rects.shape[0], n_sensors=n_sensors,
                         dim=Y.shape[1])
    # the first distances, for the first step's culling (later steps keep the bump test's)
    robots.rect_dist[:] = rect_distance(torch.from_numpy(world.rects),
                                        torch.from_numpy(pose[:, :2])).numpy()
    search = make_search(X=X, Y=Y, distinct=distinct, scores=scores, anchors=anchors,
                         kept=1 if identity else anchors.idx.shape[1],
                         robots=1 if identity else B,     # identity: no per-robot search
                         clip=bool(getattr(embedding, "clip_alpha", False)))
    draws = make_fault_draws(faults=faults, keys=None if fault_keys is None
                             else fault_keys.cpu().numpy(), robots=B, n_sensors=n_sensors)
    rows = search.aug.shape[0]
    scores_t = torch.empty(rows, 1 if identity else distinct.X.shape[0])
    return _Bundles(
        world=world, robots=robots,
        policy=make_policy(genomes=genomes.detach().cpu().numpy(), owner=owner.cpu().numpy(),
                           n_instances=policy.n_instances, identity=identity),
        search=search, faults=draws,
        laps=make_laps(on=laps and draws.code == 0, fire_margin=fire_margin, robots=B),
        aug_t=torch.from_numpy(search.aug), scan_t=None if scores is None else scores.aug_t,
        scores_t=scores_t)


def _no_clock() -> float:
    return 0.0


def _run(state: _Bundles, max_steps: int, record: bool, timing: dict | None):
    """Step every robot to its episode's end; returns the recorded poses (or None)."""
    s = state
    pose = s.robots.pose
    running = np.arange(pose.shape[0], dtype=np.int64)
    trajectory = [pose.copy()] if record else None
    scores = s.scores_t.numpy()
    # the scans' GEMM on one torch thread: numba's workers spin on the other cores after each
    # kernel, and a second torch (OpenMP) pool fighting them for the cores made a generation
    # ~20 % slower (Isomap.72.2, 2 cores: 6.9 s against 5.6 s)
    torch_threads = torch.get_num_threads()
    torch.set_num_threads(1)
    clock = time.perf_counter if timing is not None else _no_clock
    spent = np.zeros(4)                    # step kernel, GEMM, scan kernel, scans
    parts = numba.get_num_threads()        # blocks a step: asked once (some 4 us a call)
    t = 0
    try:
        while True:
            # t = 0 only senses and acts for step 1; step t moves, tests, senses for t + 1
            # (a robot's own step is t plus its offset: lap skipping moves it ahead, and back
            # at most once, so no robot needs more than 2 max_steps + 1 of these)
            t0 = clock()
            running, n_pending = kernels.step(running, t, s.world, s.robots, s.policy,
                                              s.search, s.faults, s.laps, parts)
            t1 = clock()
            spent[0] += t1 - t0
            if n_pending:
                torch.mm(s.aug_t[:n_pending], s.scan_t, out=s.scores_t[:n_pending])
                t2 = clock()
                kernels.scan_and_act(s.robots.pending[:n_pending], scores, s.robots,
                                     s.policy, s.search, parts)
                spent += (0.0, t2 - t1, clock() - t2, n_pending)
            if record and t >= 1:
                trajectory.append(pose.copy())
            if running.shape[0] == 0:
                break
            t += 1
            if t > 2 * max_steps + 1:
                raise RuntimeError("fast loop: an episode outlived its step count")
    except SystemError as exc:
        # a Ctrl-C that lands while a kernel returns surfaces as numba's SystemError; the
        # loop above saves nothing, so it is the KeyboardInterrupt the caller expects
        if isinstance(exc.__cause__ or exc.__context__, KeyboardInterrupt):
            raise KeyboardInterrupt from None
        raise
    finally:
        torch.set_num_threads(torch_threads)
    if timing is not None:
        for key, value in zip(("step", "gemm", "scan", "scans"), spent, strict=True):
            timing[key] = timing.get(key, 0) + value
    return trajectory


def _outcome(state: _Bundles, arena: Arena, trajectory, identity: bool
             ) -> tuple[Episodes, SearchStats]:
    """The batch's ``Episodes`` and ``SearchStats``, read off its state at the end."""
    robots = state.robots
    final_t, steps_t = torch.from_numpy(robots.pose), torch.from_numpy(robots.steps)
    reached_t = torch.from_numpy(robots.reached)
    reward = evaluation(reached_t, steps_t, final_t[:, 0], arena.goal_x)
    counts = robots.counts
    total = counts.sum(axis=0)
    skipped, rewound = counts[:, SKIPPED] > 0, counts[:, REWOUND] > 0
    stats = SearchStats(queries=0 if identity else int(total[SENSING]),
                        hits=0 if identity else int(total[ANSWERED]),
                        brute=int(total[BRUTE]), adopted=int(total[ADOPTED]),
                        skipped=int(total[SKIPPED]), skipped_episodes=int(skipped.sum()),
                        rewound=int(total[REWOUND]),
                        touched=tuple(np.flatnonzero(skipped | rewound).tolist()))
    traj = torch.from_numpy(np.stack(trajectory)) if trajectory is not None else None
    return Episodes(reward, steps_t, reached_t, torch.from_numpy(robots.bumped), final_t, traj,
                    int(robots.steps.sum())), stats


def no_faults(B: int, n_sensors: int) -> FaultDraws:
    """The kernels' fault bundle of no faults (``bench evolve``'s sonar pass)."""
    return make_fault_draws(robots=B, n_sensors=n_sensors)
