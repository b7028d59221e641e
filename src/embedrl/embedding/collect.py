"""Stage 1 of the paper: gather sonar readings by wandering in the collection arena.

Our choice of wandering (the paper only says "moves around for sufficient time"): each
robot holds a random action for a random 0.5 to 2 s and is re-spawned at a random free
pose after a bump.  Robots whose sensors see nothing go straight, and those readings are
dropped anyway.  Always on CPU with a seeded generator, so the data repeat bit for bit.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict

import torch

from embedrl.cache import cached
from embedrl.config import UserError
from embedrl.sim import Arena, Physics, bumped, cast_sonar, move, random_free_poses
from embedrl.sim.physics import N_SENSORS_FULL
from embedrl.sim.sonar import sensor_subset

DATA_VERSION = 1  # bump when the collection rule changes: old cache entries stop matching


def wander(arena: Arena, physics: Physics, robots: int = 64, pool: int = 30_000,
           hold_min: float = 0.5, hold_max: float = 2.0, seed: int = 0,
           sensors: int = N_SENSORS_FULL) -> torch.Tensor:
    """Firing readings [>= pool, sensors] in metres, in the order they were seen."""
    if robots < 1 or pool < 1 or not 0 < hold_min <= hold_max:
        raise UserError(f"collect: robots = {robots}, pool = {pool} must be >= 1 and "
                         f"0 < hold_min = {hold_min} <= hold_max = {hold_max}")
    gen = torch.Generator().manual_seed(seed)
    arena = arena.to("cpu")
    lo, hi = round(hold_min / physics.dt), round(hold_max / physics.dt)
    pose = random_free_poses(arena, robots, gen)
    action = torch.rand(robots, generator=gen)
    hold = torch.randint(lo, hi + 1, (robots,), generator=gen)
    kept, count = [], 0
    while count < pool:
        readings = cast_sonar(arena, pose[:, :2], pose[:, 2], sensors, physics.radius,
                              physics.max_range)
        fires = (readings < physics.max_range).any(dim=1)
        kept.append(readings[fires])
        count += int(fires.sum())
        pose = move(pose, action, fires, physics)
        hit = bumped(arena, pose[:, :2], physics.radius)
        if hit.any():
            pose[hit] = random_free_poses(arena, int(hit.sum()), gen)
        hold -= 1
        renew = hold <= 0
        if renew.any():
            n = int(renew.sum())
            action[renew] = torch.rand(n, generator=gen)
            hold[renew] = torch.randint(lo, hi + 1, (n,), generator=gen)
    return torch.cat(kept)


def collect_readings(collect: Mapping, physics: Physics) -> torch.Tensor:
    """The n_d chosen readings [n_d, collect.sensors], scaled to [0, 1]; cached on disk.

    ``collect`` is the ``collect`` group's keys (a run spec's ``collect``)."""
    cfg = {key: collect[key] for key in collect}
    cfg.setdefault("sensors", N_SENSORS_FULL)
    arena = Arena.load(cfg["arena"])
    # the 72-sonar collections keep the cache keys they had before collect.sensors existed
    key = {k: v for k, v in cfg.items() if k != "sensors" or v != N_SENSORS_FULL}
    parts = {"version": DATA_VERSION, "collect": key, "physics": asdict(physics),
             "arena": {"rects": arena.rects.tolist(), "goal_x": arena.goal_x}}

    def build() -> torch.Tensor:
        seen = wander(arena, physics, cfg["robots"], cfg["pool"], cfg["hold_min"],
                      cfg["hold_max"], cfg["seed"], cfg["sensors"])
        if seen.shape[0] < cfg["n_d"]:
            raise UserError(f"collect: n_d = {cfg['n_d']} is more than the {seen.shape[0]} "
                             "readings gathered; raise collect.pool")
        gen = torch.Generator().manual_seed(cfg["seed"] + 1)
        chosen = torch.randperm(seen.shape[0], generator=gen)[: cfg["n_d"]]
        return (seen[chosen] / physics.max_range).contiguous()

    return cached("readings", parts, build)


def readings_for(readings: torch.Tensor, sensors: int) -> torch.Tensor:
    """The same readings [n, full] seen by ``sensors`` sonars (every full/sensors-th, the
    front one kept)."""
    return readings[:, sensor_subset(sensors, readings.shape[1])].contiguous()
