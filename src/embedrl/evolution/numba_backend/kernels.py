"""The fast loop's compiled kernels (numba): one step of every running robot, and the
scans some of them wait for.

A step of robot b reads **move, sense, act** (``step_block``): lap skipping first
(``laps.skip_or_rewind``), else ``move`` (``robot.move_and_test`` and the time-out), ``sense``
(``robot.sonar``) and ``act`` (the policy, on the readings or on their translation, whose
nearest pair the incremental search answers: ``search.lookup``).  Robots whose kept
neighbours cannot certify the pair wait for the loop's one GEMM over all of them and
``scan_and_act`` (``search.rescan``).

The kernels take their state in named bundles (numba compiles namedtuples of arrays as
plain arguments; each is made by keyword beside its definition): ``robot.World``,
``robot.Robots``, ``Policy``, ``search.Search``, ``FaultDraws`` and ``laps.Laps``.
``episodes.py`` builds them and runs the loop.
"""

from __future__ import annotations

from collections import namedtuple

import numba
import numpy as np

from embedrl import kernel_cache  # noqa: F401  (first: kernels cached by all their sources)
from embedrl.evolution.numba_backend import laps
from embedrl.evolution.numba_backend.faults import chosen_nb
from embedrl.evolution.numba_backend.incremental import to_pair
from embedrl.evolution.numba_backend.robot import (
    ADOPTED,
    ANSWERED,
    BRUTE,
    ENDED,
    SENSING,
    WAITS,
    move_and_test,
    rect_distances,
    sonar,
)
from embedrl.evolution.numba_backend.search import lookup, queue_scan, rescan

F32 = np.float32

Policy = namedtuple("Policy", "genomes owner n_inst identity")
Policy.__doc__ = """genomes [G, n] f32 (the IBP part), owner [B] (robot b acts with genome
owner[b]), n_inst, identity (the readings are the policy's input: no search)."""

FaultDraws = namedtuple("FaultDraws", "code p sigma keys chosen")
FaultDraws.__doc__ = """``sim.faults`` for the kernels: code (0: none), p, sigma, each
robot's episode key [B] and chosen sensors [B, N]."""


def make_policy(*, genomes: np.ndarray, owner: np.ndarray, n_instances: int, identity: bool
                ) -> Policy:
    """genomes [G, n] (the IBP part of each), owner [B]: robot b acts with genome owner[b]."""
    return Policy(genomes=np.ascontiguousarray(genomes, dtype=F32),
                  owner=np.ascontiguousarray(owner, dtype=np.int64), n_inst=int(n_instances),
                  identity=bool(identity))


def make_fault_draws(*, faults=None, keys: np.ndarray | None = None, robots: int,
                     n_sensors: int) -> FaultDraws:
    """The draws of ``sim.faults.Faults`` for ``robots`` episodes of episode ``keys`` [B]
    (each robot's chosen sensors drawn here, once); None or inactive: code 0, no faults."""
    B = robots
    if faults is None or not faults.active:
        return FaultDraws(code=0, p=0.0, sigma=0.0, keys=np.zeros(B, np.int64),
                          chosen=np.zeros((B, n_sensors), np.bool_))
    keys = np.ascontiguousarray(keys, dtype=np.int64)
    chosen = np.zeros((B, n_sensors), np.bool_)
    k = -1 if faults.k is None else int(faults.k)
    for b in range(B):
        chosen_nb(faults.code, float(faults.p), k, keys[b], n_sensors, chosen[b])
    return FaultDraws(code=faults.code, p=float(faults.p), sigma=float(faults.sigma),
                      keys=keys, chosen=chosen)


@numba.njit(cache=True, inline="always")
def ibp_action(genome, y, n_inst, k):
    """The nearest instance's action, clipped to [0, 1] (float32 as ``IBP.act_per_robot``)."""
    best, best_d = 0, np.float32(np.inf)
    for i in range(n_inst):
        base = i * (k + 1)
        acc = np.float32(0.0)
        for j in range(k):
            t = y[j] - genome[base + j]
            acc += t * t
        if acc < best_d:
            best, best_d = i, acc
    a = genome[best * (k + 1) + k]
    return min(max(a, np.float32(0.0)), np.float32(1.0))


@numba.njit(cache=True, inline="always")
def translate(q, X, Y, i1, i2, clip, y):
    """The paper's rule for the pair (i1, i2), in float64, into y [k] (float32)."""
    seg2, dot = 0.0, 0.0
    for d in range(q.shape[0]):
        s = np.float64(X[i2, d]) - np.float64(X[i1, d])
        seg2 += s * s
        dot += (np.float64(q[d]) - np.float64(X[i1, d])) * s
    alpha = dot / seg2 if seg2 > 0 else 0.0
    if clip:
        alpha = min(max(alpha, 0.0), 1.0)
    for j in range(Y.shape[1]):
        y1 = np.float64(Y[i1, j])
        y[j] = F32(y1 + alpha * (np.float64(Y[i2, j]) - y1))



# numba 0.68 loses the writes made through a namedtuple's arrays inside a prange body
# (numba#5872, numba#7135).  So each parallel kernel splits its robots into one contiguous
# block per thread (as prange's static schedule would) and hands each block to a plain
# kernel, where the bundles are read and written by name.  Those block kernels take
# numpy's error model, as a prange body does: Python's checks every division for zero,
# which kept the sonar's loops from vectorising (a step 1.8 times slower); the results are
# the same (no division here meets a zero: ``sonar`` guards it).  And they run without
# numba's reference counts (``_nrt=False``, which their callees inherit): every read of an
# array from a bundle, and every array handed to an inlined helper, is otherwise an atomic
# increment and decrement, a few dozen of them per robot-step (a step 6 % slower without
# lap skipping, 17 to 25 % with it; docs/performance.md).  They allocate nothing (numba
# refuses to compile an allocation there: ``incremental.adopt`` copies by loops, and a
# scan's candidates go to ``search.Search``'s scratch, a row per part) and borrow every
# array from ``episodes.py``, which holds it for the whole loop.  Around them, with numba's
# runtime: ``step`` returns the robots still running as a new [running] array each step
# (``_still_running``), and ``faults.chosen_nb`` draws an episode's sensors into an
# [N] array of its own, once an episode.  Each inlined helper has one exit, too (several
# cost some 10 %).

@numba.njit(cache=True, inline="always")
def move(b, ts, world, robots):
    """Robot b's move of its step ts with its action, then the bump and goal tests and the
    time-out; returns whether its episode ended there (its outcome written)."""
    r = robots
    hit, goal = move_and_test(world, r.pose, b, r.action[b], r.fires[b], r.rect_dist[b])
    ended = hit or goal or ts == world.max_steps
    if ended:
        r.steps[b], r.reached[b], r.bumped[b] = ts, goal, hit
    return ended


@numba.njit(cache=True, inline="always")
def sense(b, ts, world, robots, faults):
    """Robot b's readings at its step ts into its row of readings; returns whether a sensor
    fires."""
    r = robots
    o = b if world.cos_o.shape[0] > 1 else 0     # each robot's own directions, or shared
    return sonar(world, r.pose[b, 0], r.pose[b, 1], r.pose[b, 2], o, r.rect_dist[b],
                 r.ray_buf[b], r.readings[b], faults, b, ts)


@numba.njit(cache=True, inline="always")
def act(b, robots, policy, search):
    """Robot b's action for its next step from the translation of its readings, where the
    kept neighbours answer the pair (``search.lookup``); else it waits for a scan (counts
    WAITS).  (The identity embedding's robots act on their readings: ``step_block``.)"""
    counts, readings, s = robots.counts, robots.readings, search
    u1, u2, ok, adopted = lookup(readings[b], s, b)
    counts[b, ADOPTED] += adopted
    if ok:
        counts[b, ANSWERED] += 1
        i1, i2 = to_pair(u1, u2, s.first, s.second)
        translate(readings[b], s.X, s.Y, i1, i2, s.clip, robots.y_buf[b])
        robots.action[b] = ibp_action(policy.genomes[policy.owner[b]], robots.y_buf[b],
                                      policy.n_inst, s.Y.shape[1])
    else:
        counts[b, WAITS] = 1


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def step_block(running, lo, hi, t, world, robots, policy, search, faults, lap):
    """``step`` for the robots running[lo:hi]: move (lap skipping first), sense, act."""
    r = robots
    for i in range(lo, hi):
        b = running[i]
        ts = t + r.offset[b]                          # robot b's own step
        ended = False
        if t >= 1:
            skipped = False
            if lap.on:
                ts, skipped = laps.skip_or_rewind(b, t, ts, world, lap, robots)
            if not skipped:
                ended = move(b, ts, world, robots)
        r.fires[b] = False
        r.action[b] = F32(0.0)
        r.counts[b, ENDED] = ended
        if ended:
            continue
        r.counts[b, WAITS] = 0                        # 1: waits for a scan
        r.fires[b] = sense(b, ts, world, robots, faults)
        if not r.fires[b]:
            continue
        r.counts[b, SENSING] += 1
        if policy.identity:                           # the readings are the policy's input
            r.action[b] = ibp_action(policy.genomes[policy.owner[b]], r.readings[b],
                                     policy.n_inst, r.readings.shape[1])
        else:
            act(b, robots, policy, search)


@numba.njit(parallel=True, cache=True)
def step(running, t, world, robots, policy, search, faults, lap, parts):
    """One step for every running robot: at t >= 1 ``move`` with the action of its step,
    then, for the robots still running, ``sense`` and ``act`` for the step after.  The
    robots that wait for a scan are listed in ``pending``, with their rows of the scan's
    GEMM (``search.aug``, ``queue_scan``).  ``parts``: blocks of robots, one a thread
    (numba.get_num_threads(), passed in: a kernel that asks it cannot be cached).
    Returns (robots still running, count pending)."""
    n = running.shape[0]
    for c in numba.prange(parts):
        step_block(running, c * n // parts, (c + 1) * n // parts, t, world, robots, policy,
                   search, faults, lap)
    return _still_running(running, robots, search)


@numba.njit(cache=True)
def _still_running(running, robots, search):
    """The robots of ``running`` whose episode goes on; lists those waiting for a scan in
    ``pending`` and queues their scans.  Returns (alive, n_pending)."""
    r = robots
    alive = np.empty(running.shape[0], np.int64)
    n_alive = n_pending = 0
    for i in range(running.shape[0]):
        b = running[i]
        if r.counts[b, ENDED] == 0:
            alive[n_alive] = b
            n_alive += 1
            if r.counts[b, WAITS] == 1:
                r.pending[n_pending] = b
                queue_scan(r.readings[b], search, n_pending)
                n_pending += 1
    return alive[:n_alive], n_pending


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def scan_block(pending, lo, hi, scores, robots, policy, search, c):
    """``scan_and_act`` for the robots pending[lo:hi], its part c."""
    s = search
    for m in range(lo, hi):
        b = pending[m]
        i1, i2, brute = rescan(robots.readings[b], scores[m], s, b, m, c)
        robots.counts[b, BRUTE] += brute
        translate(robots.readings[b], s.X, s.Y, i1, i2, s.clip, robots.y_buf[b])
        robots.action[b] = ibp_action(policy.genomes[policy.owner[b]], robots.y_buf[b],
                                      policy.n_inst, s.Y.shape[1])


@numba.njit(parallel=True, cache=True)
def scan_and_act(pending, scores, robots, policy, search, parts):
    """The robots that waited for a scan this step (scores [pending, u]: their rows of the
    GEMM): refill their kept neighbours (``rescan``), then translate and act (``parts``:
    as ``step``'s)."""
    n = pending.shape[0]
    for c in numba.prange(parts):
        scan_block(pending, c * n // parts, (c + 1) * n // parts, scores, robots, policy,
                   search, c)


@numba.njit(cache=True)
def sonar_pass(trajectory, steps, t, world, rect_dist, ray_buf, readings, faults):
    """The step kernel's sonar (and bump distances) alone, for every robot still running at
    step t of a recorded generation (trajectory [T + 1, B, 3]): ``bench evolve`` times it."""
    fires = 0
    for b in range(trajectory.shape[1]):
        if t >= steps[b]:
            continue
        x, y, h = trajectory[t, b, 0], trajectory[t, b, 1], trajectory[t, b, 2]
        rect_distances(world.rects, x, y, world.radius, rect_dist[b])
        fires += sonar(world, x, y, h, 0, rect_dist[b], ray_buf[b], readings[b], faults,
                           b, 0)
    return fires
