"""Pictures of whole distributions of runs, for the sets of conditions the findings pool
(``findings.Pool``), an arena a figure:

- ``km_figure``: Kaplan-Meier curves (lifelines) of the evaluations to the first 5 of 5
  goals, drawn as the share of runs that got there by each budget (1 - S), with the
  estimator's 95 % band; runs that never got there are censored at what they spent;
- ``profile_figure``: performance profiles (rliable): the share of runs whose final fitness
  is above each level, with stratified bootstrap 95 % bands.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from embedrl.report import stats
from embedrl.report.findings import Pool, paper_contrasts, pool
from embedrl.runs import Job


def arena_pools(jobs: list[Job], arena: str) -> list[Pool]:
    """The distinct sets the arena's contrasts name, pools first (with the conditions a
    contrast sets against a pool), the sets the folder has runs of."""
    sides, seen = [], set()
    for c in paper_contrasts():
        if c.arena != arena:
            continue
        pooled = c.right is None or len(c.right[1]) > 1 or len(c.left[1]) > 1
        for side in filter(None, (c.left, c.right)):
            if pooled and side[1] not in seen:
                seen.add(side[1])
                sides.append(side)
    pools = [pool(jobs, arena, s) for s in sides]
    return [p for p in pools if p.size]


def km_figure(arena: str, pools: list[Pool]):
    # lazy: lifelines, loaded only here
    from lifelines import KaplanMeierFitter
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for i, p in enumerate(pools):
        kmf = KaplanMeierFitter(label=f"{p.label} ({int(p.reached.sum())}/{p.size})")
        kmf.fit(p.spent, event_observed=p.reached)
        kmf.plot_cumulative_density(ax=ax, color=f"C{i % 10}", ci_alpha=0.12, linewidth=1.5)
    ax.set_xlabel("fitness evaluations")
    ax.set_ylabel("share of runs at 5 of 5 goals")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(f"'{arena}': evaluations to the first 5 of 5, Kaplan-Meier with 95% band "
                 "(runs at 5/5 of runs)", fontsize=9)
    fig.tight_layout()
    return fig


def share_above(scores: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """The share of ``scores`` (any shape) above each level of ``taus`` [L]: rliable's
    ``score_distributions`` with one comparison of arrays, not a Python call a level
    (``np.vectorize``: 6 of a report's 9 s over 2,000 resamples of four sets).  The same
    numbers: a mean of 0s and 1s is a count over the same divisor either way."""
    scores = np.asarray(scores)
    return (scores[..., None] > taus).reshape(-1, len(taus)).mean(axis=0)


def profile_figure(arena: str, pools: list[Pool]):
    # lazy: rliable, loaded only here
    from rliable import library, plot_utils
    finals = np.concatenate([p.finals for p in pools])
    taus = np.linspace(min(-0.05, finals.min()), max(0.52, finals.max()), 120)
    scores = {p.label: p.finals[:, None] for p in pools}
    with stats.seeded_rliable() as random_state:   # create_performance_profile takes no seed
        profiles, cis = library.get_interval_estimates(
            scores, lambda s: share_above(s, taus), reps=2000, random_state=random_state)
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    colors = {p.label: f"C{i % 10}" for i, p in enumerate(pools)}
    plot_utils.plot_performance_profiles(profiles, taus, performance_profile_cis=cis, ax=ax,
                                         colors=colors, xlabel="final fitness level",
                                         ylabel="share of runs above it", alpha=0.12)
    ax.legend([plt.Line2D([], [], color=colors[p.label]) for p in pools],
              [f"{p.label} ({p.size} runs)" for p in pools], fontsize=7, loc="lower left")
    ax.set_title(f"'{arena}': performance profiles of the findings' sets (bootstrap 95%)",
                 fontsize=9)
    fig.tight_layout()
    return fig

