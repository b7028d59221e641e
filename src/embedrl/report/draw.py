"""Matplotlib drawings shared by ``render`` and ``report``: arenas, sonar rays, trajectories."""

from __future__ import annotations

import math
import os

import matplotlib

# headless, every picture written to a file; unless a backend was chosen (a notebook's
# kernel sets MPLBACKEND to its inline one, and the tutorials' figures show in their cells)
if not os.environ.get("MPLBACKEND"):
    matplotlib.use("Agg")
from pathlib import Path

import matplotlib.pyplot as plt  # noqa: E402
import torch  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from embedrl.sim import Arena, cast_sonar  # noqa: E402
from embedrl.sim.sonar import sensor_offsets  # noqa: E402


def draw_arena(ax, arena: Arena) -> None:
    """Rectangles in grey, the goal line in red (SPEC: goal reached at x <= goal_x)."""
    for x0, y0, x1, y1 in arena.rects.cpu().tolist():
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor="0.35", edgecolor="0.1",
                               linewidth=0.5))
    bx0, by0, bx1, by1 = arena.bounds
    if arena.name != "collect":
        ax.plot([arena.goal_x, arena.goal_x], [by0, by1], color="red", linewidth=2,
                label="goal line")
    ax.set_xlim(bx0 - 0.3, bx1 + 0.3)
    ax.set_ylim(by0 - 0.3, by1 + 0.3)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_robot(ax, arena: Arena, pose, sensors: int = 72, radius: float = 0.3,
               max_range: float = 1.5, color="tab:blue") -> None:
    """The robot disc, its heading, and one line per sonar ray up to what it sees."""
    pose = torch.as_tensor(pose, dtype=torch.float32).reshape(1, 3)
    readings = cast_sonar(arena.to("cpu"), pose[:, :2], pose[:, 2], sensors, radius, max_range)[0]
    angles = pose[0, 2] + sensor_offsets(sensors)
    x, y = pose[0, 0].item(), pose[0, 1].item()
    for ang, r in zip(angles.tolist(), readings.tolist(), strict=True):
        fired = r < max_range
        t = r + radius
        ax.plot([x, x + t * torch.cos(torch.tensor(ang)).item()],
                [y, y + t * torch.sin(torch.tensor(ang)).item()],
                color="tab:orange" if fired else "0.75", linewidth=0.6, zorder=1)
    ax.add_patch(Circle((x, y), radius, facecolor=color, edgecolor="k", alpha=0.8, zorder=2))
    h = pose[0, 2].item()
    ax.arrow(x, y, 0.5 * torch.cos(torch.tensor(h)).item(), 0.5 * torch.sin(torch.tensor(h)).item(),
             head_width=0.12, color="k", zorder=3, length_includes_head=True)


def arena_figure(arena: Arena, sensors: int = 72, title: str | None = None):
    """The arena with the robot at each start pose and its sonar rays (paper Figs. 6 and 8)."""
    bx0, by0, bx1, by1 = arena.bounds
    w = 8.0
    fig, ax = plt.subplots(figsize=(w, max(2.5, w * (by1 - by0) / (bx1 - bx0)) + 0.6))
    draw_arena(ax, arena)
    for pose in arena.starts.cpu():
        draw_robot(ax, arena, pose, sensors)
    ax.set_title(title or f"arena '{arena.name}': {sensors} sonars at the {len(arena.starts)} "
                 "start poses (orange: ray sees an obstacle)", fontsize=9)
    fig.tight_layout()
    return fig


def worlds_figure(arenas: list[Arena], columns: int = 3, title: str | None = None):
    """A gallery of worlds (generated ones: ``render arena=generated count=12``), each with
    its start and goal line, titled by its name."""
    rows = math.ceil(len(arenas) / columns)
    fig, axes = plt.subplots(rows, columns, squeeze=False, figsize=(4.2 * columns, 1.85 * rows))
    for ax, arena in zip(axes.flat, arenas, strict=False):
        draw_arena(ax, arena)
        x, y, _ = arena.starts[0].tolist()
        ax.add_patch(Circle((x, y), 0.3, facecolor="tab:blue", edgecolor="k", alpha=0.8))
        ax.set_title(arena.name, fontsize=8)
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.tick_params(labelsize=6)
    for ax in list(axes.flat)[len(arenas):]:
        ax.axis("off")
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def trajectory_figure(arena: Arena, trajectories, reached, title: str, directions=None,
                      reach: float = 1.8):
    """Paths of one policy from each start pose. trajectories: list of [T_i, 3] arrays;
    ``directions`` [k] (rad from the heading): an evolved allocation's sensors, drawn as
    rays of length ``reach`` at each start."""
    bx0, by0, bx1, by1 = arena.bounds
    w = 8.0
    fig, ax = plt.subplots(figsize=(w, max(2.5, w * (by1 - by0) / (bx1 - bx0)) + 0.6))
    draw_arena(ax, arena)
    colors = plt.cm.viridis(torch.linspace(0, 0.9, len(trajectories)).tolist())
    for i, (path, ok) in enumerate(zip(trajectories, reached, strict=True)):
        path = torch.as_tensor(path)
        ax.plot(path[:, 0], path[:, 1], color=colors[i], linewidth=1.2,
                label=f"start {i}: {'goal' if ok else 'failed'} ({len(path) - 1} steps)")
        ax.add_patch(Circle((path[-1, 0].item(), path[-1, 1].item()), 0.3, fill=False,
                            edgecolor=colors[i]))
        if directions is not None:
            x0, y0, h0 = (float(v) for v in path[0])
            for j, a in enumerate(torch.as_tensor(directions).tolist()):
                ax.plot([x0, x0 + reach * math.cos(h0 + a)], [y0, y0 + reach * math.sin(h0 + a)],
                        color=colors[i], linewidth=0.7, linestyle="--",
                        label="evolved sensors" if i == j == 0 else None)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def save(fig, path) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
