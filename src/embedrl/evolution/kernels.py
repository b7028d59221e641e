"""The fast loop's compiled kernels (numba), one robot per iteration.

A kernel takes its state in a few named bundles (numba compiles namedtuples of arrays as
plain arguments): ``World`` (the arena and the robot's constants), ``Robots`` (each
robot's pose, outcome and scratch), ``Policy`` (genomes and who drives with which),
``Search`` (the training readings and each robot's kept neighbours), ``FaultDraws`` and
``Laps`` (``laps.py``).  ``fast.py`` builds them and runs the loop.

The rules are SPEC's, written in the same float32 operations as the reference
(``sim.world``, ``sim.sonar``, ``policy.ibp``) where a decision depends on them; where this
path computes more exactly, ``fast.py``'s docstring says so.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

from embedrl.embedding.incremental import adopt, centre, check, refill, scan_threshold, to_pair
from embedrl.evolution import laps
from embedrl.sim.faults import fault_nb

F32 = np.float32

World = namedtuple("World", "rects goal_x dt speed_free speed_sensing cos_o sin_o radius "
                            "max_range tiny reach max_steps")
World.__doc__ = """The arena and the robot: rects [R, 4] f32, goal_x, dt, speeds, radius,
max_range (f32), the sensors' direction cosines and sines cos_o, sin_o [1 or B, N] f64
(one row shared, or each robot's own), tiny (the slab test's guard), reach (culling
distance), max_steps (int)."""

Robots = namedtuple("Robots", "pose rect_dist action fires steps reached bumped readings "
                              "ray_buf y_buf counts pending offset")
Robots.__doc__ = """Per robot b: pose [B, 3] f32, rect_dist [B, R] (the last bump test's
distances, the next sonar's culling), action [B] f32 and fires [B] (for the next move),
steps / reached / bumped [B] (the outcome), readings [B, N] f32 (/ range), ray_buf
[B, 3, N] and y_buf [B, dim] scratch, counts [B, 8] int64 (the columns below), pending [B]
(who waits for a scan this step), offset [B] (robot b's own step is the loop's step plus
offset[b]: lap skipping moves a robot ahead, or back)."""

# columns of Robots.counts
SENSING, ANSWERED, BRUTE, ENDED, WAITS, ADOPTED, SKIPPED, REWOUND = range(8)

Policy = namedtuple("Policy", "genomes owner n_inst identity")
Policy.__doc__ = """genomes [G, n] f32 (the IBP part), owner [B] (robot b acts with genome
owner[b]), n_inst, identity (the readings are the policy's input: no search)."""

Search = namedtuple("Search", "X Y XS first second clip anchor_idx anchor_r anchor_n "
                              "mean x_norm_max kept_idx kept_q kept_r n_kept d32 aug q_norms")
Search.__doc__ = """The translation's operands: X [n, D] / Y [n, dim] f32 the training
readings and images, XS [u, D] their distinct rows (``incremental.DistinctReadings``:
first, second), clip (alpha clipped), the anchor sets, the scan's centring (mean,
x_norm_max); per robot its kept neighbours (kept_idx, kept_q, kept_r, n_kept), the last
check's float32 distances d32, and the scan's GEMM row aug and |qc| q_norms."""

FaultDraws = namedtuple("FaultDraws", "code p sigma keys chosen")
FaultDraws.__doc__ = """``sim.faults`` for the kernels: code (0: none), p, sigma, each
robot's episode key [B] and chosen sensors [B, N]."""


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


@numba.njit(cache=True, inline="always")
def sonar(world, x, pos_y, h, o, rect_dist, bufs, out, faults, b, index):
    """Readings / range of robot b at (x, pos_y, h) into ``out`` [N]; returns whether a
    sensor fires.  The slab test of ``sim.sonar._first_hit`` on the rectangles within
    reach, then the fault (``sim.faults``) of reading ``index`` of its episode.  o: the row
    of its sensor directions; rect_dist [R] its distances; bufs [3, N] scratch."""
    N = out.shape[0]
    inv_c, inv_s, t_hit = bufs[0], bufs[1], bufs[2]
    tiny = world.tiny
    ch, sh = math.cos(np.float64(h)), math.sin(np.float64(h))
    for k in range(N):
        c = F32(ch * world.cos_o[o, k] - sh * world.sin_o[o, k])
        s = F32(sh * world.cos_o[o, k] + ch * world.sin_o[o, k])
        inv_c[k] = np.float32(1.0) / (tiny if abs(c) < tiny else c)
        inv_s[k] = np.float32(1.0) / (tiny if abs(s) < tiny else s)
        t_hit[k] = np.float32(np.inf)
    rects = world.rects
    for r in range(rects.shape[0]):
        if not rect_dist[r] <= world.reach:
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
    max_range = world.max_range
    for k in range(N):
        reading = min(max(t_hit[k] - world.radius, np.float32(0.0)), max_range)
        if faults.code:
            reading = fault_nb(faults.code, faults.p, faults.sigma, faults.keys[b], index, k,
                               faults.chosen[b, k], reading, max_range)
        fires |= reading < max_range
        out[k] = reading / max_range
    return fires


@numba.njit(cache=True, inline="always")
def rect_distances(rects, x, y, radius, out):
    """``sonar.rect_distance`` of one robot into out [R]; returns the bump test."""
    hit = False
    for r in range(rects.shape[0]):
        dx = max(max(rects[r, 0] - x, x - rects[r, 2]), F32(0.0))
        dy = max(max(rects[r, 1] - y, y - rects[r, 3]), F32(0.0))
        out[r] = F32(math.hypot(dx, dy))
        hit |= out[r] < radius
    return hit


@numba.njit(cache=True, inline="always")
def move_and_test(world, pose, b, action, fires, rect_dist):
    """``world.move`` of robot b (heading first, kept in [-pi, pi) as torch.remainder:
    fmod, sign fix), then the bump and goal tests.  Returns (bump, goal)."""
    half_pi, pi, two_pi = F32(math.pi / 2), F32(math.pi), F32(2 * math.pi)
    turn = (action - F32(0.5)) * half_pi if fires else F32(0.0)
    speed = world.speed_sensing if fires else world.speed_free
    mod = F32(np.fmod(pose[b, 2] + turn * world.dt + pi, two_pi))
    if mod < 0:
        mod = mod + two_pi
    h = mod - pi
    step = speed * world.dt
    x = pose[b, 0] + step * F32(math.cos(h))
    y = pose[b, 1] + step * F32(math.sin(h))
    pose[b, 0], pose[b, 1], pose[b, 2] = x, y, h
    hit = rect_distances(world.rects, x, y, world.radius, rect_dist)
    return hit, (x <= world.goal_x) and not hit


@numba.njit(cache=True, inline="always")
def fast_forward(world, pose, rect_dist, b, first, last, action):
    """Robot b's moves of steps first to last at ``action``, with no sensing (``laps.py``);
    False if one of them bumps or reaches the goal (the caller then steps it as usual)."""
    for _ in range(first, last + 1):
        hit, goal = move_and_test(world, pose, b, action, True, rect_dist[b])
        if hit or goal:
            return False
    return True


# numba 0.68 loses the writes made through a namedtuple's arrays inside a prange body
# (numba#5872, numba#7135): each parallel kernel takes the arrays it writes out of their
# bundles first, and its loop writes only through those names.  Reading through a bundle
# is fine, and the bundles cost nothing (a per-robot call that took them instead made a
# step 7 times slower: numba references every array of a tuple it passes).

@numba.njit(parallel=True, cache=True)
def step(running, t, world, robots, policy, search, faults, lap):
    """One step for every running robot.  At t >= 1: move with the action of its step ts (t
    plus its offset), then bump, goal, time-out (the episode ends at step ts); where
    ``laps.closed`` finds the robot back where it was a whole lap ago, at one action all the
    way, ``fast_forward`` moves it instead to the last lap before its time-out (and back,
    should that lap disagree: ``laps.py``).  Then, for the robots still running, read the
    sonars and act for step ts + 1: identity at once, a reduction where the kept neighbours
    certify the pair (or those of the nearest training reading, ``adopt``); the others are
    listed in ``pending`` for a scan, with their rows of the scan's GEMM (``aug``) and |qc|
    (``q_norms``).
    Returns (robots still running, count in pending)."""
    pose, rect_dist, action, fires = robots.pose, robots.rect_dist, robots.action, robots.fires
    steps, reached, bumped, counts = robots.steps, robots.reached, robots.bumped, robots.counts
    readings, ray_buf, y_buf = robots.readings, robots.ray_buf, robots.y_buf
    kept_idx, kept_q, kept_r = search.kept_idx, search.kept_q, search.kept_r
    n_kept, d32 = search.n_kept, search.d32
    run_n, run_action, run_start = lap.run_n, lap.run_action, lap.run_start
    phase, saved_step, saved_pose, offset = lap.phase, lap.saved_step, lap.saved_pose, \
        robots.offset
    identity, s, last_step = policy.identity, search, world.max_steps
    for i in numba.prange(running.shape[0]):
        b = running[i]
        ts = t + offset[b]                            # robot b's own step
        ended = False
        if t >= 1:
            moved = False
            if lap.on and phase[b] == laps.VERIFYING and not (
                    fires[b] and action[b] == run_action[b]):
                # the last lap disagrees: back to where the skip began, every step sensed
                pose[b, 0], pose[b, 1], pose[b, 2] = saved_pose[b, 0], saved_pose[b, 1], \
                    saved_pose[b, 2]
                action[b], fires[b] = run_action[b], True
                ts = saved_step[b]
                offset[b] = ts - t
                counts[b, SKIPPED] = 0
                counts[b, REWOUND] += 1
                phase[b] = laps.DONE
            elif lap.on and phase[b] == laps.NORMAL:
                P = laps.closed(b, pose, fires, readings[b], action, run_n, run_action,
                                run_start, lap)
                if P > 0 and last_step - ts >= 2 * P:
                    saved_step[b] = ts
                    saved_pose[b, 0], saved_pose[b, 1], saved_pose[b, 2] = pose[b, 0], \
                        pose[b, 1], pose[b, 2]
                    if fast_forward(world, pose, rect_dist, b, ts, last_step - P, action[b]):
                        counts[b, SKIPPED] += last_step - P - ts + 1
                        ts = last_step - P            # its step now: sense for the next
                        offset[b] = ts - t
                        phase[b] = laps.VERIFYING
                        moved = True
                    else:                             # a bump or the goal on the way
                        pose[b, 0], pose[b, 1], pose[b, 2] = saved_pose[b, 0], \
                            saved_pose[b, 1], saved_pose[b, 2]
                        phase[b] = laps.DONE
            if not moved:
                hit, goal = move_and_test(world, pose, b, action[b], fires[b], rect_dist[b])
                if hit or goal or ts == last_step:
                    ended = True
                    steps[b], reached[b], bumped[b] = ts, goal, hit
        fires[b] = False
        action[b] = F32(0.0)
        if ended:
            counts[b, ENDED] = 1
            continue
        counts[b, ENDED] = 0
        o = b if world.cos_o.shape[0] > 1 else 0     # each robot's own directions, or shared
        f = sonar(world, pose[b, 0], pose[b, 1], pose[b, 2], o, rect_dist[b], ray_buf[b],
                  readings[b], faults, b, ts)
        fires[b] = f
        counts[b, WAITS] = 0                          # 1: waits for a scan
        if not f:
            continue
        counts[b, SENSING] += 1
        genome = policy.genomes[policy.owner[b]]
        if identity:
            action[b] = ibp_action(genome, readings[b], policy.n_inst, readings.shape[1])
            continue
        i1, i2, ok = check(readings[b], s.XS, kept_idx[b], kept_q[b], kept_r[b], n_kept[b],
                           d32[b])
        if not ok and i1 >= 0:
            i1, i2, ok, kept_r[b], n_kept[b] = adopt(
                readings[b], s.XS, i1, s.anchor_idx, s.anchor_r, s.anchor_n, kept_idx[b],
                kept_q[b], d32[b])
            counts[b, ADOPTED] += ok
        if not ok:
            counts[b, WAITS] = 1
            continue
        counts[b, ANSWERED] += 1
        i1, i2 = to_pair(i1, i2, s.first, s.second)
        translate(readings[b], s.X, s.Y, i1, i2, s.clip, y_buf[b])
        action[b] = ibp_action(genome, y_buf[b], policy.n_inst, s.Y.shape[1])
    return _still_running(running, robots, search)


@numba.njit(cache=True)
def _still_running(running, robots, search):
    """The robots of ``running`` whose episode goes on; lists those waiting for a scan in
    ``pending`` with their scan's GEMM row and |qc|.  Returns (alive, n_pending)."""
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
                search.q_norms[n_pending] = centre(r.readings[b], search.mean,
                                                   search.aug[n_pending])
                n_pending += 1
    return alive[:n_alive], n_pending


@numba.njit(parallel=True, cache=True)
def scan_and_act(pending, scores, robots, policy, search):
    """The robots that needed a scan this step: refill their kept neighbours from the
    scan's scores (one GEMM row each), then translate and act.  d32 [B, K] still holds
    each robot's failed check: the distances that bound the scan's selection."""
    action, counts, readings, y_buf = robots.action, robots.counts, robots.readings, robots.y_buf
    kept_idx, kept_q, kept_r, n_kept = search.kept_idx, search.kept_q, search.kept_r, \
        search.n_kept
    s = search
    D, K = s.X.shape[1], kept_idx.shape[1]
    for m in numba.prange(pending.shape[0]):
        b = pending[m]
        threshold = scan_threshold(s.d32[b], n_kept[b], K, s.q_norms[m], s.x_norm_max, D)
        u1, u2, kept_r[b], n_kept[b], fell_back = refill(
            readings[b], scores[m], s.q_norms[m], s.x_norm_max, s.XS, threshold, kept_idx[b],
            kept_q[b])
        counts[b, BRUTE] += fell_back
        i1, i2 = to_pair(u1, u2, s.first, s.second)
        translate(readings[b], s.X, s.Y, i1, i2, s.clip, y_buf[b])
        action[b] = ibp_action(policy.genomes[policy.owner[b]], y_buf[b], policy.n_inst,
                               s.Y.shape[1])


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
