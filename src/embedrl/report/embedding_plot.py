"""The paper's Figure 7: the fitted images of the chosen readings, coloured by what a
person can read off each reading (where and how near the nearest obstacle is)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import torch

from embedrl.embedding.collect import collect_readings, readings_for
from embedrl.embedding.fitted import fit_cached
from embedrl.embedding.registry import instantiate
from embedrl.evolution.spec import RunSpec
from embedrl.report.draw import save


def embedding_figure(images: torch.Tensor, readings72: torch.Tensor, title: str,
                     measures: dict | None = None, loss_curve: list | None = None):
    """images [n, k] (first two dims drawn); readings72 [n, 72] / range, the same readings;
    ``measures`` (embedding/measures.py) written under the title; a fit trained by
    epochs (the autoencoder) adds its ``loss_curve`` as a third panel."""
    nearest = readings72.argmin(dim=1)
    direction = (nearest.float() * 5.0 + 180.0) % 360.0 - 180.0   # degrees, 0 = ahead, CCW
    distance = readings72.min(dim=1).values * 1.5
    y = images[:, :2] if images.shape[1] >= 2 else torch.cat((images, torch.zeros_like(images)), 1)
    panels = 3 if loss_curve else 2
    fig, axes = plt.subplots(1, panels, figsize=(5.5 * panels, 4.6))
    s = axes[0].scatter(y[:, 0], y[:, 1], c=direction, cmap="twilight", s=5, vmin=-180, vmax=180)
    fig.colorbar(s, ax=axes[0], label="direction of nearest obstacle (deg, 0 = ahead, + = left)")
    s = axes[1].scatter(y[:, 0], y[:, 1], c=distance, cmap="viridis_r", s=5, vmin=0, vmax=1.5)
    fig.colorbar(s, ax=axes[1], label="distance to nearest obstacle (m)")
    for ax in axes[:2]:
        ax.set_xlabel("y1")
        ax.set_ylabel("y2" if images.shape[1] >= 2 else "")
    if loss_curve:
        axes[2].semilogy(range(1, len(loss_curve) + 1), loss_curve, color="tab:red")
        axes[2].set_xlabel("epoch")
        axes[2].set_ylabel("reconstruction MSE (training readings)")
        axes[2].grid(alpha=0.3)
    if measures:
        title += "\n" + measures_line(measures)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def measures_line(m: dict) -> str:
    """The measures of a fit in one line (NaN ones left out)."""
    parts = [f"trustworthiness {m['trustworthiness']:.3f}", f"continuity {m['continuity']:.3f}"]
    if not math.isnan(m["reconstruction_mse"]):
        parts.append(f"reconstruction MSE {m['reconstruction_mse']:.2e}")
    if not math.isnan(m["native_gap_mean"]):
        parts.append(f"native vs line: {m['native_gap_mean']:.3f} mean, "
                     f"{m['native_gap_p95']:.3f} p95")
    if not math.isnan(m["fit_seconds"]):
        parts.append(f"fit {m['fit_seconds']:.1f} s")
    return "; ".join(parts)


def render_embedding(cfg, out: Path | None = None) -> Path:
    # lazy: embedding.measures loads pandas, sklearn; this module does not
    from embedrl.embedding.measures import measures_for

    spec = RunSpec.from_config(cfg)
    emb, readings = spec.fitted_embedding()
    readings72 = collect_readings(spec.collect, spec.sim)
    name, k = spec.embedding_name, emb.dim
    title = (f"{name}: {spec.sensors} sensors -> {k} dims, {emb.X_.shape[0]} readings "
             f"collected in '{spec.collect['arena']}'" + ("" if k <= 2 else " (first 2 dims)"))
    path = out or Path("outputs/render") / f"embedding_{name}_{spec.sensors}_{k}.png"
    measures = measures_for(emb, readings, collect=spec.collect, physics=spec.sim,
                            sensors=spec.sensors)
    save(embedding_figure(emb.Y_, readings72, title, measures,
                          getattr(emb, "loss_curve_", None)), path)
    return path


def embedding_pictures(jobs, folder: Path) -> list[Path]:
    """Figure 7 for each (family, sensors, dim) of ``jobs`` that reduces, refitted from
    the cache (or fitted anew), into ``folder``; the paths written."""

    # lazy: embedding.measures loads pandas, sklearn; this module does not
    from embedrl.embedding.measures import measures_for

    made, seen = [], set()
    for j in jobs:
        if j.dim is None or j.family.startswith("PPO.") or (j.family, j.sensors, j.dim) in seen:
            continue
        seen.add((j.family, j.sensors, j.dim))
        spec = RunSpec.from_config(j.config, process=False)
        readings72 = collect_readings(spec.collect, spec.sim)
        readings = readings_for(readings72, j.sensors)
        emb = fit_cached(instantiate(spec.embedding, str(j.path)), readings)
        path = folder / f"{j.family}.{j.sensors}.{j.dim}.png"
        title = f"{j.family}.{j.sensors}.{j.dim}: images of the collected readings"
        measures = measures_for(emb, readings, collect=spec.collect, physics=spec.sim,
                                sensors=spec.sensors)
        save(embedding_figure(emb.Y_, readings72, title, measures,
                              getattr(emb, "loss_curve_", None)), path)
        made.append(path)
    return made
