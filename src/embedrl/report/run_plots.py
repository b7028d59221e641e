"""The pictures of one run folder: the learning curve and the best policy's trajectories."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import torch

from embedrl.evolution.state import any_unrecorded
from embedrl.evolution.validate import online_mode
from embedrl.report.draw import save, trajectory_figure
from embedrl.runs import read_metrics


def learning_curve_figure(metrics: dict[int, dict[str, np.ndarray]], title: str):
    fig, ax = plt.subplots(figsize=(7, 4))
    for r, cols in sorted(metrics.items()):
        ax.plot(cols["evaluations"], cols["best_so_far"], color="tab:blue", alpha=0.35,
                linewidth=0.8, label="best so far, each run" if r == 0 else None)
    n = min(len(c["evaluations"]) for c in metrics.values())
    evals = next(iter(metrics.values()))["evaluations"][:n]
    best = np.stack([c["best_so_far"][:n] for c in metrics.values()])
    mean = np.stack([c["mean"][:n] for c in metrics.values()])
    ax.plot(evals, best.mean(axis=0), color="tab:blue", linewidth=2.2,
            label=f"best so far, mean of {len(metrics)} runs")
    ax.plot(evals, mean.mean(axis=0), color="tab:orange", linewidth=1.5,
            label="population mean, mean of runs")
    for k in range(1, 6):
        ax.axhline(0.1 * k, color="0.85", linewidth=0.6, zorder=0)
    ax.set_xlabel("fitness evaluations")
    ax.set_ylabel("fitness (about 0.1 per goal reached, of 5)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return fig


def write_run_pictures(cfg, result) -> None:
    """learning_curve.png and trajectories.png in the run folder (``result``: evolve's)."""
    folder = result.folder
    metrics = read_metrics(folder.metrics)
    title = f"{cfg.method} in '{cfg.arena.name}'"
    save(learning_curve_figure(metrics, title), folder.path / "learning_curve.png")

    kept = result.best_embeddings
    if online_mode(cfg) != "off" and (kept is None or any_unrecorded(kept)):
        return      # the embedding its best genome scored under is lost: no true picture
    device = torch.device(cfg.device)
    condition = result.condition
    best_run = int(np.argmax(result.best_so_far))
    genome = torch.as_tensor(np.asarray(result.best_genome[best_run])[None], dtype=torch.float32,
                             device=device)
    if kept and kept[best_run] is not None:
        # the embedding its best genome scored under, not a later refit's
        condition = condition.with_embedding(kept[best_run])
    ev = condition.evaluate(genome, record=True)   # with its engine: the fitness it shows
    save(best_policy_figure(ev, condition.arena, condition.physics, condition.policy, genome,
                            title, best_run),
         folder.path / "trajectories.png")


def best_policy_figure(ev, arena, physics, policy, genome: torch.Tensor, title: str, run: int):
    """The five paths of one genome's recorded evaluation ``ev`` (``record=True``)."""
    traj, steps = ev.episodes.trajectory.cpu(), ev.episodes.steps.cpu()
    paths = [traj[: int(steps[b]) + 1, b] for b in range(traj.shape[1])]
    directions = getattr(policy, "directions", None)    # an evolved allocation
    return trajectory_figure(arena.to("cpu"), paths, ev.reached[0].tolist(),
                             f"{title}: best policy (run {run}, fitness "
                             f"{ev.fitness[0].item():.4f})",
                             None if directions is None else directions(genome.cpu())[0],
                             physics.radius + physics.max_range)
