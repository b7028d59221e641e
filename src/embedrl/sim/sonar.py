"""Batched sonar ray casting against axis-aligned rectangles.

Why not every ray against every rectangle: at B = 1024 robots, 72 rays and ~40
rectangles that is 3e6 ray-box tests a step and each temporary is 12 MB, so the
cost is memory traffic.  A sonar sees at most ``radius + max_range`` from the
centre, and most rectangles are farther than that from most robots.  So we
first find the (robot, rectangle) pairs within reach with one cheap [B, R]
distance test, then run the slab test only on those pairs' rays and take the
minimum per ray with ``index_reduce``.  Typical pairs per robot: 2 to 4.
"""

from __future__ import annotations

import math

import torch

from embedrl.sim.arena import Arena
from embedrl.sim.physics import MAX_RANGE, N_SENSORS_FULL, ROBOT_RADIUS, check_sensors


def sensor_offsets(n_sensors: int, device=None, dtype=torch.float32) -> torch.Tensor:
    """Angles of the sensors relative to the heading, [n_sensors] radians.

    Sensor ``k`` points at ``heading + 2*pi*k/n`` (sensor 0 at the front, counter-clockwise).
    Computed in float64 then cast, so that subsets of 72 give bit-identical angles."""
    k = torch.arange(n_sensors, dtype=torch.float64)
    return (2.0 * math.pi * k / n_sensors).to(device=device, dtype=dtype)


def sensor_subset(n_sensors: int, full: int = N_SENSORS_FULL) -> torch.Tensor:
    """Indices of the ``n_sensors`` kept out of ``full`` (every ``full/n``-th, front kept)."""
    check_sensors(n_sensors, full)
    return torch.arange(0, full, full // n_sensors)


def rect_distance(rects: torch.Tensor, pos: torch.Tensor) -> torch.Tensor:
    """Euclidean distance from each point to each rectangle, [B, R] (0 inside).

    rects [R, 4]; pos [B, 2]."""
    x, y = pos[:, 0:1], pos[:, 1:2]
    dx = torch.clamp(torch.maximum(rects[:, 0] - x, x - rects[:, 2]), min=0)
    dy = torch.clamp(torch.maximum(rects[:, 1] - y, y - rects[:, 3]), min=0)
    return torch.hypot(dx, dy)


def cast_sonar(
    arena: Arena,
    pos: torch.Tensor,
    heading: torch.Tensor,
    n_sensors: int,
    radius: float = ROBOT_RADIUS,
    max_range: float = MAX_RANGE,
    directions: torch.Tensor | None = None,
) -> torch.Tensor:
    """Sonar readings of a batch of robots.

    Parameters
    ----------
    arena : Arena
    pos : Tensor [B, 2]
        Robot centres (m).
    heading : Tensor [B]
        Headings (rad).
    n_sensors : int
        Equiangular sensors, sensor 0 at the front.
    radius, max_range : float
        One ray per sensor is cast from the centre; the reading is the distance from
        the body surface to the first obstacle (``t_hit - radius``).
    directions : Tensor [B, n_sensors], optional
        Each robot's own sensor angles relative to its heading (rad), instead of the
        equiangular ones (an evolved sensor allocation); given the equiangular angles, the
        readings are the same bits.

    Returns
    -------
    Tensor [B, n_sensors]
        Readings in metres, clipped to ``[0, max_range]``; ``max_range`` = nothing seen.
    """
    rects = arena.rects.to(device=pos.device, dtype=pos.dtype)
    return sonar_from_distances(rects, pos, heading, n_sensors, rect_distance(rects, pos),
                                radius, max_range, directions)


def sonar_from_distances(rects, pos, heading, n_sensors, distances, radius=ROBOT_RADIUS,
                         max_range=MAX_RANGE, directions=None):
    """``cast_sonar`` given the [B, R] centre-to-rectangle distances, which the episode
    loop already has from the previous step's bump test."""
    if directions is None:
        offsets = sensor_offsets(n_sensors, pos.device, pos.dtype)
    else:
        if directions.ndim != 2 or directions.shape != (pos.shape[0], n_sensors):
            raise ValueError(f"directions of shape {list(directions.shape)}: expected "
                             f"[robots, sensors] = [{pos.shape[0]}, {n_sensors}]")
        offsets = directions.to(device=pos.device, dtype=pos.dtype)
    angles = heading[:, None] + offsets
    t_hit = _first_hit(rects, pos, torch.cos(angles), torch.sin(angles),
                       distances <= radius + max_range)
    return torch.clamp(t_hit - radius, 0.0, max_range)


def _first_hit(rects, pos, cos, sin, within_reach):
    """Distance along each ray [B, N] to the nearest rectangle, ``inf`` if none within reach."""
    B, N = cos.shape
    out = torch.full((B, N), math.inf, device=pos.device, dtype=pos.dtype)
    robot, rect = torch.nonzero(within_reach, as_tuple=True)
    if robot.numel() == 0:
        return out
    # 1/cos with a tiny floor, so that an axis-parallel ray gives a huge finite slab
    # distance instead of 0 * inf = nan (the floor's sign does not change the hit).
    tiny = torch.finfo(pos.dtype).tiny ** 0.25
    inv_c = 1.0 / torch.where(cos.abs() < tiny, tiny, cos)
    inv_s = 1.0 / torch.where(sin.abs() < tiny, tiny, sin)
    rel = rects[rect] - pos[robot].repeat(1, 2)                      # [P, 4] box relative to origin
    inv_c, inv_s = inv_c[robot], inv_s[robot]                        # [P, N]
    tx1, tx2 = rel[:, 0:1] * inv_c, rel[:, 2:3] * inv_c
    ty1, ty2 = rel[:, 1:2] * inv_s, rel[:, 3:4] * inv_s
    t_near = torch.maximum(torch.minimum(tx1, tx2), torch.minimum(ty1, ty2))
    t_far = torch.minimum(torch.maximum(tx1, tx2), torch.maximum(ty1, ty2))
    hit = (t_near <= t_far) & (t_far >= 0)
    t = torch.where(hit, t_near.clamp(min=0), math.inf)
    return out.scatter_reduce_(0, robot[:, None].expand(-1, N), t, "amin")
