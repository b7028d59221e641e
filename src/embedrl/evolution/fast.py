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

from embedrl.embedding import Embedding
from embedrl.embedding.identity import Identity
from embedrl.embedding.incremental import (
    AnchorSets,
    CentredScores,
    DistinctReadings,
    adopt,
    centre,
    check,
    refill,
    scan_threshold,
    to_pair,
)
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation
from embedrl.sim import Arena, Episodes, Physics
from embedrl.sim.faults import Faults, chosen_nb, fault_nb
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
    """How the incremental neighbour search fared: sensing robot-steps, and how many of
    them the kept neighbours answered (the rest paid a full scan)."""

    queries: int = 0
    hits: int = 0
    brute: int = 0      # scans whose certificate failed too: answered by brute force
    adopted: int = 0    # hits answered by the kept set of the nearest training reading

    @property
    def hit_rate(self) -> float:
        return self.hits / self.queries if self.queries else math.nan


# -- the kernels, one robot per iteration ----------------------------------------------------
@numba.njit(cache=True, inline="always")
def _ibp_action(genome, y, n_inst, k):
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
def _translate(q, X, Y, i1, i2, clip, y):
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


@numba.njit(cache=True, inline="always")
def _sonar(x, h, pos_y, rects, rect_dist, cos_o, sin_o, radius, max_range, tiny, reach,
           inv_c, inv_s, t_hit, out, fault, p, sigma, key, index, chosen):
    """Readings / range of one robot into ``out`` [N]; returns whether a sensor fires.
    The slab test of ``sim.sonar._first_hit`` on the rectangles within reach, then the
    fault (``sim.faults``: code ``fault``, 0 none) of reading ``index`` of its episode."""
    N = out.shape[0]
    ch, sh = math.cos(np.float64(h)), math.sin(np.float64(h))
    for k in range(N):
        c = F32(ch * cos_o[k] - sh * sin_o[k])
        s = F32(sh * cos_o[k] + ch * sin_o[k])
        inv_c[k] = np.float32(1.0) / (tiny if abs(c) < tiny else c)
        inv_s[k] = np.float32(1.0) / (tiny if abs(s) < tiny else s)
        t_hit[k] = np.float32(np.inf)
    for r in range(rects.shape[0]):
        if not rect_dist[r] <= reach:
            continue
        r0, r1 = rects[r, 0] - x, rects[r, 1] - pos_y
        r2, r3 = rects[r, 2] - x, rects[r, 3] - pos_y
        for k in range(N):
            tx1, tx2 = r0 * inv_c[k], r2 * inv_c[k]
            ty1, ty2 = r1 * inv_s[k], r3 * inv_s[k]
            t_near = max(min(tx1, tx2), min(ty1, ty2))
            t_far = min(max(tx1, tx2), max(ty1, ty2))
            t = max(t_near, np.float32(0.0)) if (t_near <= t_far and t_far >= 0) \
                else np.float32(np.inf)
            t_hit[k] = min(t_hit[k], t)
    fires = False
    for k in range(N):
        reading = min(max(t_hit[k] - radius, np.float32(0.0)), max_range)
        if fault:
            reading = fault_nb(fault, p, sigma, key, index, k, chosen[k], reading, max_range)
        fires |= reading < max_range
        out[k] = reading / max_range
    return fires


@numba.njit(parallel=True, cache=True)
def _step(running, t, max_steps, pose, rect_dist, action, fires, steps, reached, bumped,
          rects, goal_x, dt, speed_free, speed_sensing, cos_o, sin_o, radius, max_range,
          tiny, reach, identity, X, Y, XS, first, second, clip, genomes, owner, n_inst,
          anchor_idx, anchor_r, anchor_n, fault, fault_p, fault_sigma, fault_keys, chosen,
          kept_idx, kept_q, kept_r, n_kept, d32, ray_buf, y_buf, readings, counts, pending,
          mean, aug, q_norms):
    """One step for every running robot.  At t >= 1: move with the action of step t, then
    bump, goal, time-out (the episode ends at step t).  Then, for the robots still running,
    read the sonars and act for step t + 1: identity at once, a reduction where the kept
    neighbours certify the pair (or those of the nearest training reading, ``adopt``); the
    others are listed in ``pending`` for a scan, with their rows of the scan's GEMM
    (``aug``) and |qc| (``q_norms``).  Returns (robots still running, count in pending)."""
    half_pi, pi, two_pi = F32(math.pi / 2), F32(math.pi), F32(2 * math.pi)
    for i in numba.prange(running.shape[0]):
        b = running[i]
        ended = False
        if t >= 1:
            # world.move: heading first, kept in [-pi, pi) (torch.remainder: fmod, sign fix)
            f = fires[b]
            turn = (action[b] - F32(0.5)) * half_pi if f else F32(0.0)
            speed = speed_sensing if f else speed_free
            mod = F32(np.fmod(pose[b, 2] + turn * dt + pi, two_pi))
            if mod < 0:
                mod = mod + two_pi
            h = mod - pi
            step = speed * dt
            x = pose[b, 0] + step * F32(math.cos(h))
            y = pose[b, 1] + step * F32(math.sin(h))
            pose[b, 0], pose[b, 1], pose[b, 2] = x, y, h
            hit = _rect_distances(rects, x, y, radius, rect_dist[b])
            goal = (x <= goal_x) and not hit
            if hit or goal or t == max_steps:
                ended = True
                steps[b], reached[b], bumped[b] = t, goal, hit
        fires[b] = False
        action[b] = F32(0.0)
        if ended:
            counts[b, 3] = 1                      # ended at this step
            continue
        counts[b, 3] = 0
        o = b if cos_o.shape[0] > 1 else 0        # each robot's own directions, or shared
        f = _sonar(pose[b, 0], pose[b, 2], pose[b, 1], rects, rect_dist[b], cos_o[o], sin_o[o],
                   radius, max_range, tiny, reach, ray_buf[b, 0], ray_buf[b, 1],
                   ray_buf[b, 2], readings[b], fault, fault_p, fault_sigma, fault_keys[b], t,
                   chosen[b])
        fires[b] = f
        counts[b, 4] = 0                          # 1: waits for a scan
        if not f:
            continue
        counts[b, 0] += 1
        genome = genomes[owner[b]]
        if identity:
            action[b] = _ibp_action(genome, readings[b], n_inst, readings.shape[1])
            continue
        i1, i2, ok = check(readings[b], XS, kept_idx[b], kept_q[b], kept_r[b], n_kept[b],
                           d32[b])
        if not ok and i1 >= 0:
            i1, i2, ok, kept_r[b], n_kept[b] = adopt(
                readings[b], XS, i1, anchor_idx, anchor_r, anchor_n, kept_idx[b], kept_q[b],
                d32[b])
            counts[b, 5] += ok
        if not ok:
            counts[b, 4] = 1
            continue
        counts[b, 1] += 1
        i1, i2 = to_pair(i1, i2, first, second)
        _translate(readings[b], X, Y, i1, i2, clip, y_buf[b])
        action[b] = _ibp_action(genome, y_buf[b], n_inst, Y.shape[1])
    alive = np.empty(running.shape[0], np.int64)
    n_alive = n_pending = 0
    for i in range(running.shape[0]):
        b = running[i]
        if counts[b, 3] == 0:
            alive[n_alive] = b
            n_alive += 1
            if counts[b, 4] == 1:
                pending[n_pending] = b
                q_norms[n_pending] = centre(readings[b], mean, aug[n_pending])
                n_pending += 1
    return alive[:n_alive], n_pending


@numba.njit(parallel=True, cache=True)
def _scan_and_act(pending, scores, q_norms, x_norm_max, XS, first, second, X, Y, clip, readings,
                  genomes, owner, n_inst, kept_idx, kept_q, kept_r, n_kept, d32, y_buf,
                  action, counts):
    """The robots that needed a scan this step: refill their kept neighbours from the
    scan's scores (one GEMM row each), then translate and act.  d32 [B, K] still holds
    each robot's failed check: the distances that bound the scan's selection."""
    D, K = X.shape[1], kept_idx.shape[1]
    for m in numba.prange(pending.shape[0]):
        b = pending[m]
        threshold = scan_threshold(d32[b], n_kept[b], K, q_norms[m], x_norm_max, D)
        u1, u2, kept_r[b], n_kept[b], fell_back = refill(
            readings[b], scores[m], q_norms[m], x_norm_max, XS, threshold, kept_idx[b],
            kept_q[b])
        counts[b, 2] += fell_back
        i1, i2 = to_pair(u1, u2, first, second)
        _translate(readings[b], X, Y, i1, i2, clip, y_buf[b])
        action[b] = _ibp_action(genomes[owner[b]], y_buf[b], n_inst, Y.shape[1])


@numba.njit(cache=True)
def sonar_pass(trajectory, steps, t, rects, cos_o, sin_o, radius, max_range, tiny, reach,
               rect_dist, ray_buf, readings):
    """The step kernel's sonar (and bump distances) alone, for every robot still running at
    step t of a recorded generation (trajectory [T + 1, B, 3]): ``bench evolve`` times it."""
    fires = 0
    for b in range(trajectory.shape[1]):
        if t >= steps[b]:
            continue
        x, y, h = trajectory[t, b, 0], trajectory[t, b, 1], trajectory[t, b, 2]
        _rect_distances(rects, x, y, radius, rect_dist[b])
        fires += _sonar(x, h, y, rects, rect_dist[b], cos_o[0], sin_o[0], radius, max_range,
                        tiny, reach, ray_buf[b, 0], ray_buf[b, 1], ray_buf[b, 2], readings[b],
                        0, 0.0, 0.0, 0, 0, ray_buf[b, 0] < 0)
    return fires


@numba.njit(cache=True, inline="always")
def _rect_distances(rects, x, y, radius, out):
    """``sonar.rect_distance`` of one robot into out [R]; returns the bump test."""
    hit = False
    for r in range(rects.shape[0]):
        dx = max(max(rects[r, 0] - x, x - rects[r, 2]), F32(0.0))
        dy = max(max(rects[r, 1] - y, y - rects[r, 3]), F32(0.0))
        out[r] = F32(math.hypot(dx, dy))
        hit |= out[r] < radius
    return hit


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


def _fault_operands(faults: Faults | None, keys: torch.Tensor | None, B: int, n_sensors: int):
    """(code, p, sigma, keys [B], chosen [B, N]) for the kernels (code 0: no faults)."""
    if faults is None or not faults.active:
        return 0, 0.0, 0.0, np.zeros(B, np.int64), np.zeros((B, n_sensors), np.bool_)
    keys = np.ascontiguousarray(keys.cpu().numpy(), dtype=np.int64)
    chosen = np.zeros((B, n_sensors), np.bool_)
    k = -1 if faults.k is None else int(faults.k)
    for b in range(B):
        chosen_nb(faults.code, float(faults.p), k, keys[b], n_sensors, chosen[b])
    return faults.code, float(faults.p), float(faults.sigma), keys, chosen


class _NoAnchors:
    """Identity needs no search: one-row placeholders for the kernels' arguments."""
    idx = np.zeros((1, 1), np.int64)
    r, n = np.zeros(1), np.zeros(1, np.int64)


def run_episodes_fast(arena: Arena, n_sensors: int, starts: torch.Tensor, genomes: torch.Tensor,
                      owner: torch.Tensor, policy: IBP | Allocation, embedding: Embedding | None,
                      physics: Physics | None = None, cached: int = 64, record: bool = False,
                      directions: torch.Tensor | None = None, timing: dict | None = None,
                      faults: Faults | None = None, fault_keys: torch.Tensor | None = None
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
    timing : dict, optional
        Adds the seconds spent in the step kernel, the scans' GEMM and the scan kernel
        (keys ``step``, ``gemm``, ``scan``; the rest of the loop is Python), and the scans'
        count (``scans``), for ``bench evolve --after``.

    Returns the same ``Episodes`` (reward, steps, reached, bumped, final_pose, robot_steps)
    and the neighbour search's statistics.
    """
    physics = physics or Physics()
    if not supports(embedding, starts.device):
        raise ValueError(f"the fast loop does not serve {type(embedding).__name__} on "
                         f"{starts.device}; use the reference loop")
    if not isinstance(cached, int) or isinstance(cached, bool) or cached < 2:
        raise ValueError(f"cached = {cached!r}: expected an integer >= 2")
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
    clip = bool(getattr(embedding, "clip_alpha", False))
    X, Y, distinct, search, anchors = _search_of(embedding, n_sensors, cached)
    K = anchors.idx.shape[1]
    if policy.state_dim != Y.shape[1]:
        raise ValueError(f"policy.state_dim = {policy.state_dim} but the embedding gives "
                         f"{Y.shape[1]} dims")
    K_rows = 1 if identity else B
    pose = np.ascontiguousarray(starts.cpu().numpy(), dtype=F32).copy()
    rect_dist = np.empty((B, rects.shape[0]), F32)
    action, fires = np.zeros(B, F32), np.zeros(B, np.bool_)
    steps, reached, bumped = np.zeros(B, np.int64), np.zeros(B, np.bool_), np.zeros(B, np.bool_)
    kept_idx = np.zeros((K_rows, K), np.int64)
    kept_q = np.zeros((K_rows, n_sensors), F32)
    kept_r, n_kept = np.zeros(K_rows), np.zeros(K_rows, np.int64)
    d32 = np.zeros((K_rows, K), F32)
    ray_buf = np.empty((B, 3, n_sensors), F32)
    y_buf = np.empty((B, Y.shape[1]), F32)
    readings = np.empty((B, n_sensors), F32)
    counts = np.zeros((B, 6), np.int64)   # sensing, answered, brute, 2 flags, adopted
    pending = np.empty(B, np.int64)
    # the scan's operands, filled by _step for the robots it lists: [q - mean, 1] and |qc|
    aug = np.zeros((K_rows, n_sensors + 1), F32)
    q_norms = np.zeros(K_rows)
    mean = np.zeros(n_sensors, F32) if identity else search.mean
    aug_t = torch.from_numpy(aug)
    scores_t = torch.empty(K_rows, 1 if identity else distinct.X.shape[0])
    scores = scores_t.numpy()
    if isinstance(policy, Allocation):        # the kernels see the IBP part of each genome
        genomes = policy.ibp_genomes(genomes)
    genomes_np = np.ascontiguousarray(genomes.detach().cpu().numpy(), dtype=F32)
    owner_np = np.ascontiguousarray(owner.cpu().numpy(), dtype=np.int64)
    consts = (rects, F32(arena.goal_x), F32(physics.dt), F32(physics.speed_free),
              F32(physics.speed_sensing), np.cos(offsets), np.sin(offsets),
              F32(physics.radius), F32(physics.max_range),
              F32(torch.finfo(torch.float32).tiny ** 0.25),
              F32(physics.radius + physics.max_range + 1e-3),  # culling only: any margin
              identity, X, Y, distinct.X, distinct.first, distinct.second,
              clip,
              genomes_np, owner_np, policy.n_instances, anchors.idx, anchors.r,
              anchors.n, *_fault_operands(faults, fault_keys, B, n_sensors))
    # the first distances, for the first step's culling (later steps keep the bump test's)
    rect_dist[:] = rect_distance(torch.from_numpy(rects), torch.from_numpy(pose[:, :2])).numpy()
    running = np.arange(B, dtype=np.int64)
    trajectory = [pose.copy()] if record else None
    # the scans' GEMM on one torch thread: numba's workers spin on the other cores after each
    # kernel, and a second torch (OpenMP) pool fighting them for the cores made a generation
    # ~20 % slower (Isomap.72.2, 2 cores: 6.9 s against 5.6 s)
    torch_threads = torch.get_num_threads()
    torch.set_num_threads(1)
    clock = time.perf_counter if timing is not None else _no_clock
    spent = np.zeros(4)                    # step kernel, GEMM, scan kernel, scans
    try:
        for t in range(0, physics.max_steps + 1):
            # t = 0 only senses and acts for step 1; step t moves, tests, senses for t + 1
            t0 = clock()
            running, n_pending = _step(running, t, physics.max_steps, pose, rect_dist, action,
                                       fires, steps, reached, bumped, *consts, kept_idx, kept_q,
                                       kept_r, n_kept, d32, ray_buf, y_buf, readings,
                                       counts, pending, mean, aug, q_norms)
            t1 = clock()
            spent[0] += t1 - t0
            if n_pending:
                who = pending[:n_pending]
                torch.mm(aug_t[:n_pending], search.aug_t, out=scores_t[:n_pending])
                t2 = clock()
                _scan_and_act(who, scores, q_norms, search.x_norm_max, distinct.X, distinct.first,
                              distinct.second, X, Y, clip, readings,
                              genomes_np, owner_np, policy.n_instances, kept_idx, kept_q,
                              kept_r, n_kept, d32, y_buf, action, counts)
                spent += (0.0, t2 - t1, clock() - t2, n_pending)
            if record and t >= 1:
                trajectory.append(pose.copy())
            if running.shape[0] == 0:
                break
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
    final = pose
    final_t, steps_t, reached_t = torch.from_numpy(final), torch.from_numpy(steps), \
        torch.from_numpy(reached)
    reward = evaluation(reached_t, steps_t, final_t[:, 0], arena.goal_x)
    total = counts.sum(axis=0)
    stats = SearchStats(0 if identity else int(total[0]), 0 if identity else int(total[1]),
                        int(total[2]), int(total[5]))
    traj = torch.from_numpy(np.stack(trajectory)) if record else None
    return Episodes(reward, steps_t, reached_t, torch.from_numpy(bumped), final_t, traj,
                    int(steps.sum())), stats

