"""The best policy of a run folder as a moving picture: ``python -m embedrl.render FOLDER
animate=true`` (render.py reads the options).

One frame every ``stride`` steps of the best run's best genome, its five episodes side by
side in the arena (one robot a start, in the colours of ``trajectories.png``): each robot,
its sonar rays (orange: the ray sees an obstacle), the path so far, the goal line, and for
each robot the instance of the Instance-Based Policy that is active and the turn it gives.
The episodes are the recorded evaluation of the genome (``Condition.evaluate(record=True)``,
the loop whose fitness the folder records); what the robot senses at a frame is cast again
from its pose, as the simulator casts it (without faults: an animation of a faulty run shows
the world, not the faults). Written by matplotlib's animation writers: Pillow for GIF (with
matplotlib), ffmpeg for MP4 (where it is installed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from matplotlib import animation
from matplotlib.collections import LineCollection
from matplotlib.patches import Circle
from tqdm import tqdm

from embedrl.config import UserError
from embedrl.policy.allocation import Allocation
from embedrl.report.draw import draw_arena, plt
from embedrl.sim import cast_sonar
from embedrl.sim.sonar import sensor_offsets

FORMATS = ("gif", "mp4")


@dataclass(frozen=True)
class Frames:
    """What each frame shows, [F, S, ...] for F frames and S starts."""

    steps: np.ndarray        # [F] the step each frame shows
    poses: np.ndarray        # [F, S, 3]
    readings: np.ndarray     # [F, S, sensors] in metres
    instance: np.ndarray     # [F, S] the active instance, -1 where no sonar fires
    turn: np.ndarray         # [F, S] the action in [0, 1], nan where no sonar fires
    ended: np.ndarray        # [S] the step each episode ended
    reached: np.ndarray      # [S] bool


def episode_frames(condition, genome: torch.Tensor, stride: int | None = None,
                   max_frames: int = 150) -> tuple[Frames, float, int]:
    """The frames of ``genome`` [n] on ``condition`` (a ``rebuild.Condition``), one every
    ``stride`` steps (default: the longest episode in ``max_frames``) and the last; returns
    them, the genome's fitness and the stride."""
    if isinstance(condition.policy, Allocation):
        raise UserError("animate=true draws an Instance-Based Policy's active instance; this "
                        "folder evolved a sensor allocation (policy.kind=allocation)")
    genome = genome.reshape(1, -1).to(torch.float32)
    ev = condition.evaluate(genome, record=True)
    trajectory, ended = ev.episodes.trajectory.cpu(), ev.episodes.steps.cpu().numpy()
    last = int(ended.max())
    stride = stride or max(1, math.ceil(last / max_frames))
    steps = np.unique(np.r_[np.arange(0, last + 1, stride), last])
    poses = trajectory[torch.as_tensor(steps)]                       # [F, S, 3]
    physics, F, S = condition.physics, len(steps), poses.shape[1]
    flat = poses.reshape(F * S, 3)
    readings = cast_sonar(condition.arena, flat[:, :2], flat[:, 2], condition.sensors,
                          physics.radius, physics.max_range)         # [F * S, sensors]
    fires = (readings < physics.max_range).any(dim=1)
    y = readings / physics.max_range
    if condition.embedding is not None:
        y = condition.embedding.transform(y)
    states, actions = condition.policy.split(genome[0])              # [I, k], [I, 1]
    winner = ((y[:, None, :].to(states.dtype) - states) ** 2).sum(dim=-1).argmin(dim=-1)
    turn = actions[winner, 0].clamp(0.0, 1.0)
    instance = torch.where(fires, winner, torch.full_like(winner, -1))
    turn = torch.where(fires, turn, torch.full_like(turn, math.nan))
    frames = Frames(steps, poses.numpy(), readings.reshape(F, S, -1).numpy(),
                    instance.reshape(F, S).numpy(), turn.reshape(F, S).numpy(), ended,
                    ev.reached[0].numpy())
    return frames, float(ev.fitness[0]), stride


def animation_figure(condition, frames: Frames, title: str):
    """(figure, update(i) drawing frame i) for matplotlib's ``FuncAnimation``."""
    arena, physics = condition.arena.to("cpu"), condition.physics
    bx0, by0, bx1, by1 = arena.bounds
    S = frames.poses.shape[1]
    fig, ax = plt.subplots(figsize=(10.5, max(2.5, 8.0 * (by1 - by0) / (bx1 - bx0)) + 0.8))
    draw_arena(ax, arena)
    colors = plt.cm.viridis(np.linspace(0, 0.9, S))
    offsets = sensor_offsets(condition.sensors).numpy()
    rays = LineCollection([], linewidths=0.5, zorder=1)
    ax.add_collection(rays)
    paths = [ax.plot([], [], color=colors[s], linewidth=1.0)[0] for s in range(S)]
    bodies = [ax.add_patch(Circle((0, 0), physics.radius, facecolor=colors[s], edgecolor="k",
                                  alpha=0.85, zorder=2)) for s in range(S)]
    headings = [ax.plot([], [], color="k", linewidth=1.2, zorder=3)[0] for _ in range(S)]
    status = ax.text(1.02, 1.0, "", transform=ax.transAxes, va="top", ha="left",
                     fontsize=7, family="monospace")
    ax.set_title(title, fontsize=9)
    fig.tight_layout(rect=(0, 0, 0.76, 1))

    def update(i: int):
        step = int(frames.steps[i])
        segments, ray_colors, lines = [], [], [f"step {step:>5}"]
        for s in range(S):
            x, y, h = frames.poses[i, s]
            done = step >= frames.ended[s]
            path = frames.poses[: i + 1, s]
            paths[s].set_data(path[:, 0], path[:, 1])
            bodies[s].center = (x, y)
            bodies[s].set_alpha(0.35 if done else 0.85)
            headings[s].set_data([x, x + 0.45 * math.cos(h)], [y, y + 0.45 * math.sin(h)])
            if not done:
                for angle, r in zip(h + offsets, frames.readings[i, s], strict=True):
                    reach = r + physics.radius
                    segments.append([(x, y), (x + reach * math.cos(angle),
                                              y + reach * math.sin(angle))])
                    ray_colors.append("tab:orange" if r < physics.max_range else "0.8")
            if done:
                state = "goal" if frames.reached[s] else "ended"
                lines.append(f"start {s}: {state} at step {frames.ended[s]}")
            elif frames.instance[i, s] < 0:
                lines.append(f"start {s}: nothing seen, straight")
            else:
                lines.append(f"start {s}: instance {frames.instance[i, s]}, "
                             f"turn {frames.turn[i, s]:.2f}")
        rays.set_segments(segments)
        rays.set_color(ray_colors)
        status.set_text("\n".join(lines))
        return [rays, status, *paths, *bodies, *headings]

    return fig, update


def write_animation(condition, genome: torch.Tensor, path: Path, title: str, fps: int = 20,
                    stride: int | None = None, dpi: int = 80, max_frames: int = 150) -> Path:
    """Animate ``genome``'s five episodes into ``path`` (.gif or .mp4); ``stride`` steps a
    frame (default: the longest episode over ``max_frames`` frames); a progress bar."""
    fmt = path.suffix.lstrip(".").lower()
    if fmt not in FORMATS:
        raise UserError(f"out = {path}: expected a file ending in .gif or .mp4")
    if fmt == "mp4" and not animation.writers.is_available("ffmpeg"):
        raise UserError("format=mp4 needs ffmpeg on the PATH; format=gif needs nothing more")
    frames, fitness, stride = episode_frames(condition, genome, stride, max_frames)
    fig, update = animation_figure(condition, frames,
                                   f"{title} (fitness {fitness:.4f}, a frame every {stride} "
                                   "steps)")
    movie = animation.FuncAnimation(fig, update, frames=len(frames.steps), blit=False)
    writer = (animation.PillowWriter(fps=fps) if fmt == "gif"
              else animation.FFMpegWriter(fps=fps))
    path.parent.mkdir(parents=True, exist_ok=True)
    with tqdm(total=len(frames.steps), desc=f"drawing {path.name}", unit="frame",
              disable=None) as bar:      # a terminal only: not a log file or a notebook
        movie.save(path, writer=writer, dpi=dpi,
                   progress_callback=lambda i, n: bar.update(1))
    plt.close(fig)
    return path
