"""The summary table: per arena and method, final fitness with its 95 % interval, the
success rate of the best policies, and evaluations to the first full success."""

from __future__ import annotations

import warnings

import numpy as np
from scipy import stats

from embedrl.cache import csv_text
from embedrl.report.collect_runs import Job

COLUMNS = ["arena", "method", "runs", "evaluations", "final_mean", "ci95_low", "ci95_high",
           "success_rate", "runs_full_success", "evals_to_full_success_median", "status"]


def mean_ci(values: np.ndarray, level: float = 0.95) -> tuple[float, float, float]:
    """Mean and Student-t confidence interval over runs (a single run: the value itself)."""
    values = np.asarray(values, dtype=float)
    m = float(values.mean())
    if len(values) < 2:
        return m, m, m
    half = float(stats.t.ppf(0.5 + level / 2, len(values) - 1) * values.std(ddof=1)
                 / np.sqrt(len(values)))
    return m, m - half, m + half


def gap_ci(finals, reference, level: float = 0.95) -> tuple[float, float, float]:
    """Mean of ``finals`` minus mean of ``reference`` (the runs' final best-so-far), and
    Welch's interval of that difference (0 wide where neither set varies)."""
    a, b = np.asarray(finals, dtype=float), np.asarray(reference, dtype=float)
    gap = float(a.mean() - b.mean())
    if len(a) < 2 or len(b) < 2:
        return gap, gap, gap
    if a.var() == b.var() == 0:          # scipy's interval would be nan
        return gap, gap, gap
    with warnings.catch_warnings():     # a set of equal finals (runs at the ceiling)
        warnings.simplefilter("ignore", RuntimeWarning)   # is a variance of 0, not a loss
        ci = stats.ttest_ind(a, b, equal_var=False).confidence_interval(level)
    return gap, float(ci.low), float(ci.high)


def best_policy_successes(cols: dict) -> int:
    """Goals (of 5) of the run's best policy: that of the generation where best_so_far
    was last raised."""
    best = cols["best_so_far"][-1]
    idx = int(np.flatnonzero(cols["best"] == best)[0]) if (cols["best"] == best).any() else -1
    return int(cols["successes"][idx])


def full_successes(cols: dict) -> np.ndarray:
    """Indices of the run's generations whose best policy reached 5 of 5 goals."""
    return np.flatnonzero(cols["successes"] >= 5)


def finals_of(job: Job) -> np.ndarray:
    """[runs]: each run's final best-so-far, in run order."""
    return np.array([c["best_so_far"][-1] for _, c in sorted(job.metrics.items())])


def row_of(job: Job) -> dict:
    finals = finals_of(job)
    m, lo, hi = mean_ci(finals)
    successes = [best_policy_successes(c) for c in job.metrics.values()]
    firsts = []
    for cols in job.metrics.values():
        full = full_successes(cols)
        if full.size:
            firsts.append(int(cols["evaluations"][full[0]]))
    evals = int(min(c["evaluations"][-1] for c in job.metrics.values()))
    return {"arena": job.arena, "method": job.label, "runs": len(job.metrics),
            "evaluations": evals, "final_mean": m, "ci95_low": lo, "ci95_high": hi,
            "success_rate": float(np.mean(successes)) / 5.0,
            "runs_full_success": f"{len(firsts)}/{len(job.metrics)}",
            "evals_to_full_success_median": int(np.median(firsts)) if firsts else "",
            "status": job.status}


def summary_rows(jobs: list[Job]) -> list[dict]:
    return [row_of(j) for j in sorted((j for j in jobs if j.metrics), key=_order)]


def _order(job: Job):
    rank = {"IBP": 0, "Isomap": 1, "KernelPCA": 2}.get(job.family, 3)
    return job.arena, rank, job.family, -(job.dim or 0), -job.sensors, job.label


def to_csv(rows: list[dict]) -> str:
    return csv_text([{k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()}
                     for r in rows], COLUMNS)


def to_markdown(rows: list[dict]) -> str:
    head = ["arena", "method", "runs", "evals", "final fitness (95% CI)", "success rate",
            "runs with 5/5", "evals to first 5/5 (median)", "status"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append("| " + " | ".join([
            r["arena"], r["method"], str(r["runs"]), str(r["evaluations"]),
            f"{r['final_mean']:.3f} ({r['ci95_low']:.3f} to {r['ci95_high']:.3f})",
            f"{r['success_rate']:.2f}", r["runs_full_success"],
            str(r["evals_to_full_success_median"] or "-"), r["status"]]) + " |")
    return "\n".join(lines) + "\n"
