"""The fast episode loop: simulator step, translation and policy fused in compiled kernels.

``sim.world.run_episodes`` is the readable reference: each step issues some 40 small
torch ops, and in the long tail of a generation (a few robots that circle near a wall for
10,000 steps) that fixed cost is most of the time.  Here a step is one compiled kernel
over the running robots (numba; move and test, then sonar, translation and action), plus,
for the few robots whose kept neighbours no longer certify the translation's answer, one
float32 GEMM over all training readings and a second kernel.  The neighbour search is
incremental and exact (``embedding/incremental.py``).  Why not one compiled loop per
robot's whole episode (no steps at all): a robot's full scan alone is then a GEMV that
streams all training readings (~30 us here), while batched over the step's robots the
GEMM reuses them (~3 us a robot).

The rules are SPEC's, written in the same float32 operations as the reference where a
decision depends on them (motion, bump, goal, the sonar's slab test, the policy's
distances).  Where this path computes more exactly it says so: ray directions are
``cos(h + o)`` by rotation in float64 (the reference rounds ``h + o`` to float32 first),
and the translation's nearest pair and ``alpha`` are exact in float64
(``embedding/incremental.py``); the reference ranks by a float32 GEMM.  So an episode
whose reading sits on a decision edge can end a few steps apart; tests count how often.

The kernels live in ``kernels.py`` (they take their state in named bundles: ``World``,
``Robots``, ``Policy``, ``Search``, ``FaultDraws``, ``laps.Laps``); lap skipping
(``engine.laps``, ``laps.py``) moves a robot that is back where it was a whole lap ago, at
one action all the way, through the rest of its episode without sensing.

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

import numpy as np
import torch

from embedrl.config import UserError
from embedrl.embedding import Embedding
from embedrl.embedding.identity import Identity
from embedrl.embedding.incremental import AnchorSets, CentredScores, DistinctReadings
from embedrl.evolution import kernels
from embedrl.evolution.kernels import SKIPPED, FaultDraws, Policy, Robots, Search, World
from embedrl.evolution.laps import MODES, make_laps
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation
from embedrl.sim import Arena, Episodes, Physics
from embedrl.sim.faults import Faults, chosen_nb
from embedrl.sim.sonar import rect_distance, sensor_offsets
from embedrl.sim.world import evaluation

F32 = np.float32


def supports(embedding: Embedding, device: torch.device) -> bool:
    """Whether the fast loop computes what ``embedding.transform`` would (on ``device``)."""
    if torch.device(device).type != "cpu":
        return False
    if embedding is None or isinstance(embedding, Identity):   # None: raw readings
        return True
    return (type(embedding).transform is Embedding.transform
            and embedding.projection == "line" and embedding.neighbors == "exact")


@dataclass
class SearchStats:
    """How the incremental neighbour search fared (sensing robot-steps, and how many of
    them the kept neighbours answered: the rest paid a full scan), and how many robot-steps
    lap skipping moved without sensing."""

    queries: int = 0
    hits: int = 0
    brute: int = 0      # scans whose certificate failed too: answered by brute force
    adopted: int = 0    # hits answered by the kept set of the nearest training reading
    skipped: int = 0    # robot-steps moved by ``kernels.fast_forward`` (laps.py)
    skipped_episodes: int = 0
    rewound: int = 0    # skips undone: the episode's last lap disagreed (laps.py)
    touched: tuple = ()  # the robots whose episode a skip moved or a rewind undid

    @property
    def hit_rate(self) -> float:
        return self.hits / self.queries if self.queries else math.nan


# -- the loop --------------------------------------------------------------------------------
def _no_clock() -> float:
    return 0.0


_SEARCHES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _search_of(embedding: Embedding, n_sensors: int, cached: int):
    """(X, Y, distinct readings, their scan's operands, their anchor sets) of an embedding,
    built once per fitted embedding and K (the anchor sets are a scan per training reading)."""
    if embedding is None or isinstance(embedding, Identity):
        X = np.zeros((1, n_sensors), F32)
        distinct = DistinctReadings(X)
        return X, X, distinct, None, _NoAnchors()
    key = (embedding.X_, embedding.Y_, cached)    # a refit replaces X_ and Y_
    built = _SEARCHES.get(embedding)
    if built is None or built[0][0] is not key[0] or built[0][1] is not key[1] \
            or built[0][2] != cached:
        X = np.ascontiguousarray(embedding.X_.numpy(), dtype=F32)
        Y = np.ascontiguousarray(embedding.Y_.numpy(), dtype=F32)
        distinct = DistinctReadings(X)        # the search runs over the distinct readings
        search = CentredScores(torch.from_numpy(distinct.X))
        anchors = AnchorSets(distinct.X, search, min(cached, distinct.X.shape[0]))
        built = (key, (X, Y, distinct, search, anchors))
        _SEARCHES[embedding] = built
    return built[1]


def _fault_draws(faults: Faults | None, keys: torch.Tensor | None, B: int, n_sensors: int
                 ) -> FaultDraws:
    """The kernels' fault bundle (code 0: no faults)."""
    if faults is None or not faults.active:
        return FaultDraws(0, 0.0, 0.0, np.zeros(B, np.int64), np.zeros((B, n_sensors), np.bool_))
    keys = np.ascontiguousarray(keys.cpu().numpy(), dtype=np.int64)
    chosen = np.zeros((B, n_sensors), np.bool_)
    k = -1 if faults.k is None else int(faults.k)
    for b in range(B):
        chosen_nb(faults.code, float(faults.p), k, keys[b], n_sensors, chosen[b])
    return FaultDraws(faults.code, float(faults.p), float(faults.sigma), keys, chosen)


class _NoAnchors:
    """Identity needs no search: one-row placeholders for the kernels' arguments."""
    idx = np.zeros((1, 1), np.int64)
    r, n = np.zeros(1), np.zeros(1, np.int64)


def make_world(arena: Arena, physics: Physics, offsets: np.ndarray) -> World:
    """The kernels' ``World``: ``arena`` and ``physics`` with the sensors at ``offsets``
    [1 or B, N] (radians from the heading, float64)."""
    rects = np.ascontiguousarray(arena.rects.cpu().numpy(), dtype=F32)
    return World(rects, F32(arena.goal_x), F32(physics.dt), F32(physics.speed_free),
                 F32(physics.speed_sensing), np.cos(offsets), np.sin(offsets),
                 F32(physics.radius), F32(physics.max_range),
                 F32(torch.finfo(torch.float32).tiny ** 0.25),
                 F32(physics.radius + physics.max_range + 1e-3),  # culling only: any margin
                 int(physics.max_steps))


def no_faults(B: int, n_sensors: int) -> FaultDraws:
    return _fault_draws(None, None, B, n_sensors)


def run_episodes_fast(arena: Arena, n_sensors: int, starts: torch.Tensor, genomes: torch.Tensor,
                      owner: torch.Tensor, policy: IBP | Allocation, embedding: Embedding | None,
                      physics: Physics | None = None, cached: int = 64, record: bool = False,
                      directions: torch.Tensor | None = None, timing: dict | None = None,
                      faults: Faults | None = None, fault_keys: torch.Tensor | None = None,
                      laps: str = "skip", lap_fire_margin: float = 0.01
                      ) -> tuple[Episodes, SearchStats]:
    """``run_episodes`` for robots driven by IBP genomes through ``embedding``.

    Parameters
    ----------
    starts : Tensor [B, 3] float32 (CPU)
    genomes : Tensor [G, n_params]
    owner : Tensor [B] int64
        Robot b acts with genome ``owner[b]``.
    cached : int
        Neighbours kept per robot by the incremental search (``K``).
    record : bool
        Keep every pose, [T+1, B, 3] with ended robots held (for pictures of a few robots).
    directions : Tensor [B, n_sensors], optional
        Each robot's own sensor angles from its heading (an ``Allocation`` policy's);
        ``embedding`` is then None (the raw readings are the policy's input).
    faults, fault_keys : Faults and Tensor [B] int64, optional
        Sonar faults drawn from each episode's key (``sim.faults``; the same draws as
        ``run_episodes``).
    laps : ``"skip"`` or ``"off"``
        Move a robot that is back where it was a whole lap ago, at one action all the way,
        to its episode's end without sensing (``laps.py``).  Never under faults or with
        ``record``.
    lap_fire_margin : float
        Metres inside the sonar range that every step of such a lap must see.
    timing : dict, optional
        Adds the seconds spent in the step kernel, the scans' GEMM and the scan kernel
        (keys ``step``, ``gemm``, ``scan``; the rest of the loop is Python), and the scans'
        count (``scans``), for ``bench evolve --after``.

    Returns the same ``Episodes`` (reward, steps, reached, bumped, final_pose, robot_steps)
    and the neighbour search's statistics.
    """
    physics = physics or Physics()
    if not supports(embedding, starts.device):
        raise UserError(f"the fast loop does not serve {type(embedding).__name__} on "
                         f"{starts.device}; use the reference loop")
    if not isinstance(cached, int) or isinstance(cached, bool) or cached < 2:
        raise UserError(f"cached = {cached!r}: expected an integer >= 2")
    if laps not in MODES:
        raise UserError(f"engine.laps = {laps!r}: expected one of {', '.join(MODES)}")
    if not 0 <= lap_fire_margin < physics.max_range:
        raise UserError(f"engine.lap_fire_margin = {lap_fire_margin!r}: expected metres in "
                         f"[0, {physics.max_range})")
    B = starts.shape[0]
    rects = np.ascontiguousarray(arena.rects.cpu().numpy(), dtype=F32)
    if directions is None:
        offsets = sensor_offsets(n_sensors, dtype=torch.float32).double().numpy()[None, :]
    else:
        offsets = np.ascontiguousarray(directions.detach().cpu().numpy(), dtype=np.float64)
        if offsets.shape != (B, n_sensors):
            raise ValueError(f"directions of shape {list(offsets.shape)}: expected "
                             f"[{B}, {n_sensors}]")
    identity = embedding is None or isinstance(embedding, Identity)
    X, Y, distinct, scores_of, anchors = _search_of(embedding, n_sensors, cached)
    K = anchors.idx.shape[1]
    if policy.state_dim != Y.shape[1]:
        raise ValueError(f"policy.state_dim = {policy.state_dim} but the embedding gives "
                         f"{Y.shape[1]} dims")
    world = make_world(arena, physics, offsets)
    pose = np.ascontiguousarray(starts.cpu().numpy(), dtype=F32).copy()
    robots = Robots(pose, np.empty((B, rects.shape[0]), F32), np.zeros(B, F32),
                    np.zeros(B, np.bool_), np.zeros(B, np.int64), np.zeros(B, np.bool_),
                    np.zeros(B, np.bool_), np.empty((B, n_sensors), F32),
                    np.empty((B, 3, n_sensors), F32), np.empty((B, Y.shape[1]), F32),
                    np.zeros((B, 8), np.int64), np.empty(B, np.int64), np.zeros(B, np.int64))
    if isinstance(policy, Allocation):        # the kernels see the IBP part of each genome
        genomes = policy.ibp_genomes(genomes)
    drive = Policy(np.ascontiguousarray(genomes.detach().cpu().numpy(), dtype=F32),
                   np.ascontiguousarray(owner.cpu().numpy(), dtype=np.int64),
                   policy.n_instances, identity)
    rows = 1 if identity else B               # identity needs no per-robot search state
    aug = np.zeros((rows, n_sensors + 1), F32)   # the scan's GEMM rows [q - mean, 1]
    search = Search(X, Y, distinct.X, distinct.first, distinct.second,
                    bool(getattr(embedding, "clip_alpha", False)), anchors.idx, anchors.r,
                    anchors.n, np.zeros(n_sensors, F32) if identity else scores_of.mean,
                    0.0 if identity else scores_of.x_norm_max, np.zeros((rows, K), np.int64),
                    np.zeros((rows, n_sensors), F32), np.zeros(rows), np.zeros(rows, np.int64),
                    np.zeros((rows, K), F32), aug, np.zeros(rows))
    draws = _fault_draws(faults, fault_keys, B, n_sensors)
    lap = make_laps(laps == "skip" and draws.code == 0 and not record,
                    lap_fire_margin / physics.max_range, B)
    aug_t = torch.from_numpy(aug)
    scores_t = torch.empty(rows, 1 if identity else distinct.X.shape[0])
    scores = scores_t.numpy()
    # the first distances, for the first step's culling (later steps keep the bump test's)
    robots.rect_dist[:] = rect_distance(torch.from_numpy(rects),
                                        torch.from_numpy(pose[:, :2])).numpy()
    running = np.arange(B, dtype=np.int64)
    trajectory = [pose.copy()] if record else None
    # the scans' GEMM on one torch thread: numba's workers spin on the other cores after each
    # kernel, and a second torch (OpenMP) pool fighting them for the cores made a generation
    # ~20 % slower (Isomap.72.2, 2 cores: 6.9 s against 5.6 s)
    torch_threads = torch.get_num_threads()
    torch.set_num_threads(1)
    clock = time.perf_counter if timing is not None else _no_clock
    spent = np.zeros(4)                    # step kernel, GEMM, scan kernel, scans
    t = 0
    try:
        while True:
            # t = 0 only senses and acts for step 1; step t moves, tests, senses for t + 1
            # (a robot's own step is t plus its offset: lap skipping moves it ahead, and back
            # at most once, so no robot needs more than 2 max_steps + 1 of these)
            t0 = clock()
            running, n_pending = kernels.step(running, t, world, robots, drive, search, draws,
                                              lap)
            t1 = clock()
            spent[0] += t1 - t0
            if n_pending:
                torch.mm(aug_t[:n_pending], scores_of.aug_t, out=scores_t[:n_pending])
                t2 = clock()
                kernels.scan_and_act(robots.pending[:n_pending], scores, robots, drive, search)
                spent += (0.0, t2 - t1, clock() - t2, n_pending)
            if record and t >= 1:
                trajectory.append(pose.copy())
            if running.shape[0] == 0:
                break
            t += 1
            if t > 2 * physics.max_steps + 1:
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
    final_t, steps_t = torch.from_numpy(pose), torch.from_numpy(robots.steps)
    reached_t = torch.from_numpy(robots.reached)
    reward = evaluation(reached_t, steps_t, final_t[:, 0], arena.goal_x)
    total = robots.counts.sum(axis=0)
    stats = SearchStats(0 if identity else int(total[kernels.SENSING]),
                        0 if identity else int(total[kernels.ANSWERED]),
                        int(total[kernels.BRUTE]), int(total[kernels.ADOPTED]),
                        int(total[SKIPPED]), int((robots.counts[:, SKIPPED] > 0).sum()),
                        int(total[kernels.REWOUND]),
                        tuple(np.flatnonzero((robots.counts[:, SKIPPED] > 0)
                                             | (robots.counts[:, kernels.REWOUND] > 0)).tolist()))
    traj = torch.from_numpy(np.stack(trajectory)) if record else None
    return Episodes(reward, steps_t, reached_t, torch.from_numpy(robots.bumped), final_t, traj,
                    int(robots.steps.sum())), stats
