"""The paper's Figure 7: the fitted images of the chosen readings, coloured by what a
person can read off each reading (where and how near the nearest obstacle is)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import torch

from embedrl.embedding.collect import collect_readings
from embedrl.embedding.stage import embedding_name, fitted_embedding, physics_of
from embedrl.report.draw import save


def embedding_figure(images: torch.Tensor, readings72: torch.Tensor, title: str):
    """images [n, k] (first two dims drawn); readings72 [n, 72] / range, the same readings."""
    nearest = readings72.argmin(dim=1)
    direction = (nearest.float() * 5.0 + 180.0) % 360.0 - 180.0   # degrees, 0 = ahead, CCW
    distance = readings72.min(dim=1).values * 1.5
    y = images[:, :2] if images.shape[1] >= 2 else torch.cat((images, torch.zeros_like(images)), 1)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    s = axes[0].scatter(y[:, 0], y[:, 1], c=direction, cmap="twilight", s=5, vmin=-180, vmax=180)
    fig.colorbar(s, ax=axes[0], label="direction of nearest obstacle (deg, 0 = ahead, + = left)")
    s = axes[1].scatter(y[:, 0], y[:, 1], c=distance, cmap="viridis_r", s=5, vmin=0, vmax=1.5)
    fig.colorbar(s, ax=axes[1], label="distance to nearest obstacle (m)")
    for ax in axes:
        ax.set_xlabel("y1")
        ax.set_ylabel("y2" if images.shape[1] >= 2 else "")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def render_embedding(cfg, out: Path | None = None) -> Path:
    emb, _ = fitted_embedding(cfg)
    readings72 = collect_readings(cfg.collect, physics_of(cfg))
    name = embedding_name(cfg)
    k = emb.dim
    title = (f"{name}: {cfg.sensors} sensors -> {k} dims, {emb.X_.shape[0]} readings "
             f"collected in '{cfg.collect.arena}'" + ("" if k <= 2 else " (first 2 dims)"))
    path = out or Path("outputs/render") / f"embedding_{name}_{cfg.sensors}_{k}.png"
    save(embedding_figure(emb.Y_, readings72, title), path)
    return path
