"""One robot in the fast loop (numba): its world, its state, and the rules that move it and
read its sonars.

``World`` holds what every robot shares (the arena, the physics, the sensors' directions),
``Robots`` what each robot has (pose, outcome, scratch); ``make_world`` and ``make_robots``
build them by keyword.  ``move_and_test`` and ``sonar`` are ``sim.world.move``, the bump
and goal tests and ``sim.sonar`` for robot ``b``, in the same float32 operations as the
reference where a decision depends on them (``episodes.py``'s docstring says where this path
computes more exactly).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

from embedrl import kernel_cache  # noqa: F401  (first: kernels cached by all their sources)
from embedrl.evolution.numba_backend.faults import fault_nb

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


def make_world(*, rects: np.ndarray, goal_x: float, physics, offsets: np.ndarray) -> World:
    """The ``World`` of an arena (``rects`` [R, 4], ``goal_x``) and a ``sim.Physics``,
    with the sensors at ``offsets`` [1 or B, N] (radians from the heading, float64)."""
    return World(rects=np.ascontiguousarray(rects, dtype=F32), goal_x=F32(goal_x),
                 dt=F32(physics.dt), speed_free=F32(physics.speed_free),
                 speed_sensing=F32(physics.speed_sensing), cos_o=np.cos(offsets),
                 sin_o=np.sin(offsets), radius=F32(physics.radius),
                 max_range=F32(physics.max_range),
                 tiny=F32(float(np.finfo(np.float32).tiny) ** 0.25),
                 reach=F32(physics.radius + physics.max_range + 1e-3),  # culling: any margin
                 max_steps=int(physics.max_steps))


def make_robots(*, pose: np.ndarray, n_rects: int, n_sensors: int, dim: int) -> Robots:
    """B robots at ``pose`` [B, 3] float32 (kept, not copied: the loop moves them), none
    ended, with scratch for ``n_rects`` rectangles, ``n_sensors`` readings and ``dim``
    embedded dims."""
    B = pose.shape[0]
    return Robots(pose=pose, rect_dist=np.empty((B, n_rects), F32), action=np.zeros(B, F32),
                  fires=np.zeros(B, np.bool_), steps=np.zeros(B, np.int64),
                  reached=np.zeros(B, np.bool_), bumped=np.zeros(B, np.bool_),
                  readings=np.empty((B, n_sensors), F32),
                  ray_buf=np.empty((B, 3, n_sensors), F32), y_buf=np.empty((B, dim), F32),
                  counts=np.zeros((B, 8), np.int64), pending=np.empty(B, np.int64),
                  offset=np.zeros(B, np.int64))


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
