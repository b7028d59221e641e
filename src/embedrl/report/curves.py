"""Learning curves laid out like the paper's Figures 9 to 11: one figure per arena; a panel
for no reduction on top (and one for evolved sensor directions, ``Alloc.k``, where a sweep
has them), then one column per reduction (Isomap, Kernel PCA, plugins) and one row per
dimension; one line per sensor count, the mean over runs with its 95 % percentile bootstrap
band (runs resampled: ``stats.boot_band``), dashed for an embedding refitted online with
alignment (``+align``) and dotted without (``+raw``)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from embedrl.names import MethodId
from embedrl.report.stats import boot_band
from embedrl.report.summary import episodes_of
from embedrl.runs import Job

FAMILY_ORDER = {"Isomap": 0, "KernelPCA": 1}
UNREDUCED = {"IBP": "no reduction (IBP)", "Alloc": "evolved sensor directions (Alloc)",
             "PPO.IBP": "PPO, no reduction"}
VARIANT_STYLES = {"": "-", "align": "--", "raw": ":"}
SENSOR_COLORS = {72: "tab:blue", 24: "tab:orange", 12: "tab:green", 6: "tab:red",
                 4: "tab:purple", 3: "tab:brown", 360: "tab:olive", 120: "tab:cyan"}


def curve(job: Job) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """evaluations, mean, low, high of best_so_far over the job's runs (common length):
    the mean and its percentile bootstrap 95 % band."""
    cols = list(job.metrics.values())
    n = min(len(c["best_so_far"]) for c in cols)
    x = cols[0]["evaluations"][:n]
    ys = np.stack([c["best_so_far"][:n] for c in cols])
    low, high = boot_band(ys)
    return x, ys.mean(axis=0), low, high


def arena_figure(arena: str, jobs: list[Job], max_columns: int | None = None):
    """``max_columns``: wrap each dimension's row of reductions onto rows of at most that
    many panels (a comparison of many families at one dimension); None: one row each."""
    jobs = [j for j in jobs if j.arena == arena and j.metrics]
    reduced = sorted({j.family for j in jobs if j.dim is not None},
                     key=lambda f: (FAMILY_ORDER.get(f, 9), f))
    dims = sorted({j.dim for j in jobs if j.dim is not None})
    # the no-reduction families the sweep has (IBP first, as the paper's top row); IBP's
    # empty panel only where there is nothing else to draw
    unreduced = sorted({j.family for j in jobs if j.dim is None},
                       key=lambda f: (f != "IBP", f)) or ([] if reduced else ["IBP"])
    ncols = max(1, min(len(reduced), max_columns or len(reduced)))
    wraps = -(-len(reduced) // ncols) if reduced else 1      # rows a dimension takes
    nrows = len(unreduced) + len(dims) * wraps
    fig = plt.figure(figsize=(5.2 * ncols, 2.9 * nrows))
    grid = fig.add_gridspec(nrows, ncols)
    panels = {(fam, None): fig.add_subplot(grid[r, :]) for r, fam in enumerate(unreduced)}
    lowest = min((c["best_so_far"].min() for j in jobs for c in j.metrics.values()), default=0)
    # a goal is worth about 0.1 an episode: 0.55 holds five starts, k worlds a generation
    # (arena.per_generation) sum k times as many
    top = 0.11 * max((episodes_of(j) for j in jobs), default=5)
    for c, fam in enumerate(reduced):
        for r, d in enumerate(dims):
            panels[(fam, d)] = fig.add_subplot(
                grid[len(unreduced) + r * wraps + c // ncols, c % ncols])
    for (fam, d), ax in panels.items():
        members = sorted((j for j in jobs if j.family == fam and j.dim == d),
                         key=lambda j: (-j.sensors, j.method))
        for j in members:
            x, m, lo, hi = curve(j)
            color = SENSOR_COLORS.get(j.sensors)
            variant = "+".join(MethodId.parse(j.method).variants)
            label = f"{j.label} ({len(j.metrics)} runs)"
            if len(x) == 1:  # one generation so far: a line and a band need two points
                ax.errorbar(x, m, yerr=[m - lo, hi - m], fmt="o", color=color, markersize=4,
                            capsize=3, label=label)
                continue
            ax.plot(x, m, color=color, linewidth=1.6, label=label,
                    linestyle=VARIANT_STYLES.get(variant, "-."))
            ax.fill_between(x, lo, hi, color=color, alpha=0.15, linewidth=0)
        title = UNREDUCED.get(fam, fam) if d is None else f"{fam}, {d} dims"
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("fitness evaluations", fontsize=8)
        ax.set_ylabel("fitness", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_ylim(min(-0.05, lowest - 0.02), top)
        for k in range(1, round(top / 0.11) + 1):
            ax.axhline(0.1 * k, color="0.9", linewidth=0.5, zorder=0)
        if members:
            ax.legend(fontsize=7, loc="lower right", ncol=2)
        else:
            ax.text(0.5, 0.5, "no runs", ha="center", va="center", transform=ax.transAxes,
                    color="0.5")
    fig.suptitle(f"'{arena}': best fitness so far, mean over runs with a bootstrap 95% band",
                 fontsize=11)
    fig.tight_layout()
    return fig
