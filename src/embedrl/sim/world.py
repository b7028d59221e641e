"""The robot's motion, bumps, the goal, and batched episodes (SPEC: the robot and the world).

Every function works on a batch of robots at once, in the dtype and on the device of
its inputs.  ``run_episodes`` is what evolution uses: it steps only the robots whose
episode is still running, so a finished robot costs nothing.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import torch

from embedrl.sim.arena import Arena
from embedrl.sim.fault_draws import apply_faults
from embedrl.sim.faults import Faults
from embedrl.sim.physics import ROBOT_RADIUS, Physics
from embedrl.sim.sonar import rect_distance, sonar_from_distances


def move(pose: torch.Tensor, action: torch.Tensor, fires: torch.Tensor,
         physics: Physics = Physics()) -> torch.Tensor:
    """One unicycle step: heading first, then position.

    pose [B, 3] (x, y, heading); action [B] in [0, 1]; fires [B] bool.
    Turn rate ``(a - 0.5) * pi/2`` rad/s while sensing, none when nothing fires.
    The heading is kept in [-pi, pi) so that float32 keeps its precision over 10^4 steps."""
    turn = torch.where(fires, (action - 0.5) * (math.pi / 2), 0.0)
    speed = torch.where(fires, physics.speed_sensing, physics.speed_free)
    heading = torch.remainder(pose[:, 2] + turn * physics.dt + math.pi, 2 * math.pi) - math.pi
    step = speed * physics.dt
    x = pose[:, 0] + step * torch.cos(heading)
    y = pose[:, 1] + step * torch.sin(heading)
    return torch.stack((x, y, heading), dim=1)


def bumped(arena: Arena, pos: torch.Tensor, radius: float = ROBOT_RADIUS) -> torch.Tensor:
    """[B] bool: the robot disc overlaps a rectangle (centre closer than ``radius``)."""
    rects = arena.rects.to(device=pos.device, dtype=pos.dtype)
    return (rect_distance(rects, pos) < radius).any(dim=1)


def random_free_poses(arena: Arena, n: int, generator: torch.Generator,
                      clearance: float = ROBOT_RADIUS) -> torch.Tensor:
    """[n, 3] poses drawn uniformly inside the arena's bounds, centre more than
    ``clearance`` from every rectangle, heading uniform in [-pi, pi).  CPU, seeded."""
    x0, y0, x1, y1 = arena.bounds
    rects = arena.rects.cpu()
    out = torch.empty(0, 3)
    while out.shape[0] < n:
        m = 2 * (n - out.shape[0]) + 16
        cand = torch.rand(m, 3, generator=generator, dtype=torch.float64)
        cand = cand * torch.tensor([x1 - x0, y1 - y0, 2 * math.pi], dtype=torch.float64)
        cand = (cand + torch.tensor([x0, y0, -math.pi], dtype=torch.float64)).float()
        free = (rect_distance(rects, cand[:, :2]) > clearance).all(dim=1)
        out = torch.cat((out, cand[free]))
    return out[:n]


def evaluation(reached: torch.Tensor, steps: torch.Tensor, x: torch.Tensor,
               goal_x: float) -> torch.Tensor:
    """The examination's evaluation (paper V-C), [B].

    Goal reached after ``T`` steps: ``0.1 + 1/T``; otherwise ``-(1/T) * (x - goal_x)``."""
    inv_t = 1.0 / steps.to(x.dtype)
    return torch.where(reached, 0.1 + inv_t, -inv_t * (x - goal_x))


@dataclass
class Episodes:
    """Outcome of a batch of episodes; every tensor is [B]."""

    reward: torch.Tensor     # the evaluation of each episode
    steps: torch.Tensor      # steps taken (int64)
    reached: torch.Tensor    # bool: the goal
    bumped: torch.Tensor     # bool
    final_pose: torch.Tensor  # [B, 3]
    trajectory: torch.Tensor | None = None  # [T+1, B, 3] when recorded (ended robots held)
    robot_steps: int = 0     # sum of steps over the batch, for throughput figures


ActFn = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]


def run_episodes(starts: torch.Tensor, act: ActFn, *, arena: Arena, n_sensors: int,
                 physics: Physics = Physics(), record: bool = False,
                 on_step: Callable[[int, int], None] | None = None,
                 directions: torch.Tensor | None = None, faults: Faults | None = None,
                 fault_keys: torch.Tensor | None = None) -> Episodes:
    """Run a batch of episodes to their end.

    Order inside a step (SPEC): read sonars, act, move, then test bump, goal, time-out.

    Parameters
    ----------
    starts : Tensor [B, 3]
        Start pose of each robot; its dtype and device are the simulation's.
    act : callable ``(robots [A] int64, sonar [A, n_sensors] in [0, 1]) -> actions [A]``
        Called each step for the running robots whose sensors fire (the others go
        straight and need no policy); ``robots`` are indices into the batch.
    arena : Arena
    n_sensors : int
    record : bool
        Keep every pose (for pictures); off in evolution.
    on_step : callable ``(step, running)``, optional
        Progress hook.
    directions : Tensor [B, n_sensors], optional
        Each robot's own sensor angles relative to its heading (``cast_sonar``).
    faults, fault_keys : Faults and Tensor [B] int64, optional
        Sonar faults, drawn from each episode's key (``sim.faults``), applied to the
        readings before the fires test and the policy.
    """
    device, dtype = starts.device, starts.dtype
    arena = arena.to(device)
    B = starts.shape[0]
    pose = starts.clone()
    reward = torch.zeros(B, device=device, dtype=dtype)
    steps = torch.zeros(B, device=device, dtype=torch.int64)
    reached = torch.zeros(B, device=device, dtype=torch.bool)
    bump = torch.zeros(B, device=device, dtype=torch.bool)
    trajectory = [pose.clone()] if record else None
    running = torch.arange(B, device=device)
    p = pose
    rects = arena.rects.to(dtype=dtype)
    distances = rect_distance(rects, p[:, :2])     # reused: bump test now, culling next step
    robot_steps = 0
    for t in range(1, physics.max_steps + 1):
        readings = sonar_from_distances(rects, p[:, :2], p[:, 2], n_sensors, distances,
                                        physics.radius, physics.max_range,
                                        None if directions is None else directions[running])
        if faults is not None and faults.active:        # reading t - 1: after t - 1 moves
            readings = apply_faults(faults, readings, fault_keys[running], t - 1,
                                    physics.max_range)
        fires = (readings < physics.max_range).any(dim=1)
        sensing = torch.nonzero(fires).squeeze(1)
        if sensing.numel():
            action = torch.zeros(p.shape[0], device=device, dtype=dtype)
            action[sensing] = act(running[sensing], readings[sensing] / physics.max_range).to(dtype)
        else:
            action = fires.to(dtype)  # all zeros; nobody senses, nobody turns
        p = move(p, action, fires, physics)
        robot_steps += p.shape[0]
        distances = rect_distance(rects, p[:, :2])
        hit = (distances < physics.radius).any(dim=1)
        goal = (p[:, 0] <= arena.goal_x) & ~hit
        ended = hit | goal | (t == physics.max_steps)
        pose[running] = p
        if record:
            trajectory.append(pose.clone())
        if on_step is not None:
            on_step(t, p.shape[0])
        if ended.any():
            idx = running[ended]
            steps[idx] = t
            reached[idx] = goal[ended]
            bump[idx] = hit[ended]
            reward[idx] = evaluation(goal[ended], steps[idx], p[ended, 0], arena.goal_x)
            keep = ~ended
            running, p, distances = running[keep], p[keep], distances[keep]
            if running.numel() == 0:
                break
    traj = torch.stack(trajectory) if record else None
    return Episodes(reward, steps, reached, bump, pose, traj, robot_steps)
