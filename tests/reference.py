"""Independent float64 references of SPEC's rules, written plainly (loops, no batching).

They share no code with ``embedrl.sim``: rays are intersected with each rectangle's four
edges as line segments, not with the slab method the package uses.
"""

from __future__ import annotations

import math

import numpy as np

RADIUS, MAX_RANGE, DT = 0.3, 1.5, 0.05


def ray_segment(ox, oy, dx, dy, ax, ay, bx, by):
    """Distance along the ray (o + t d, t >= 0) to segment a-b, or inf."""
    ex, ey = bx - ax, by - ay
    den = dx * ey - dy * ex
    if abs(den) < 1e-15:
        return math.inf  # parallel: the perpendicular edges of the box catch it
    t = ((ax - ox) * ey - (ay - oy) * ex) / den
    u = ((ax - ox) * dy - (ay - oy) * dx) / den
    if t >= 0 and -1e-12 <= u <= 1 + 1e-12:
        return t
    return math.inf


def ray_rect(ox, oy, dx, dy, rect):
    x0, y0, x1, y1 = rect
    edges = [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]
    return min(ray_segment(ox, oy, dx, dy, *e) for e in edges)


def sonar(rects, x, y, heading, n, angles=None):
    """Readings of n equiangular sensors, or of sensors at ``angles`` (rad, from the heading)."""
    out = []
    for k in range(n):
        ang = heading + (2 * math.pi * k / n if angles is None else angles[k])
        dx, dy = math.cos(ang), math.sin(ang)
        t = min(ray_rect(x, y, dx, dy, r) for r in rects)
        out.append(min(max(t - RADIUS, 0.0), MAX_RANGE))
    return np.array(out)


def point_rect(x, y, rect):
    x0, y0, x1, y1 = rect
    return math.hypot(max(x0 - x, 0, x - x1), max(y0 - y, 0, y - y1))


def episode(rects, goal_x, start, n, action, max_steps=10_000):
    """One examination with a constant action; returns (steps, reward, reached, bumped)."""
    return policy_episode(rects, goal_x, start, n, lambda readings: action, max_steps)


def ibp_episode(rects, goal_x, start, n, genome, max_steps=10_000):
    """One examination of an Instance-Based Policy over the raw readings / range (IBP.n):
    genome [(n + 1) * I] laid out instance by instance; the nearest instance's action,
    clipped to [0, 1], drives the turn.  Returns (steps, reward, reached, bumped)."""
    instances = np.asarray(genome, dtype=np.float64).reshape(-1, n + 1)

    def act(readings):
        d = ((instances[:, :n] - readings / MAX_RANGE) ** 2).sum(axis=1)
        return min(max(instances[int(np.argmin(d)), n], 0.0), 1.0)
    return policy_episode(rects, goal_x, start, n, act, max_steps)


def policy_episode(rects, goal_x, start, n, act, max_steps=10_000):
    """One examination; ``act(readings in metres) -> action`` where a sensor fires.
    Read, act, move (heading first), then bump, goal, time-out."""
    x, y, h = (float(v) for v in start)
    for t in range(1, max_steps + 1):
        readings = sonar(rects, x, y, h, n)
        if (readings < MAX_RANGE).any():
            h += (act(readings) - 0.5) * math.pi / 2 * DT
            speed = 0.2
        else:
            speed = 0.5
        x += speed * DT * math.cos(h)
        y += speed * DT * math.sin(h)
        if any(point_rect(x, y, r) < RADIUS for r in rects):
            return t, -(1 / t) * (x - goal_x), False, True
        if x <= goal_x:
            return t, 0.1 + 1 / t, True, False
    return max_steps, -(1 / max_steps) * (x - goal_x), False, False
