"""The summary table: per arena and method, the runs' final fitness (mean with a
bootstrap and a Student-t interval, median, interquartile mean), the runs that reached 5 of
5 goals (with Wilson's interval), and the time to learn (COCO's expected running time to
the first 5 of 5, with a bootstrap interval).  The statistics are ``report/stats.py``'s.

Columns of ``summary.csv``:

- ``final_mean``, ``boot_low``/``boot_high``: the mean of the runs' final best-so-far and
  its percentile bootstrap 95 % interval (inside the runs' range by construction);
  ``t_low``/``t_high``: Student's t-interval of the same mean, kept for comparison (it
  assumes a normal mean, and reaches outside the runs where they are bimodal);
- ``median``, ``iqm``: of the runs' finals;
- ``success_rate``, ``success_low``/``success_high``: the share of runs that had a policy
  at 5 of 5 goals in some generation (``runs_full_success`` counts them), Wilson's interval;
- ``best_goal_share``: the mean over runs of the goals (of 5) their best policy reached, / 5
  (of 5 x k, / 5 x k, on k worlds a generation: ``arena.per_generation``);
- ``ert``, ``ert_low``/``ert_high``: all evaluations spent by all runs (to the first 5 of
  5, or to the budget) over the runs that got there; inf where none did;
- ``evals_to_full_success_median``: the median over the runs that got there.
"""

from __future__ import annotations

import numpy as np

from embedrl.report import stats, tables
from embedrl.runs import Job

COLUMNS = ["arena", "method", "runs", "evaluations", "final_mean", "boot_low", "boot_high",
           "t_low", "t_high", "median", "iqm", "success_rate", "success_low", "success_high",
           "runs_full_success", "best_goal_share", "ert", "ert_low", "ert_high",
           "evals_to_full_success_median", "status"]
FORMATS = {"ert": ".1f", "ert_low": ".1f", "ert_high": ".1f"}


def best_policy_successes(cols: dict) -> int:
    """Goals (of 5) of the run's best policy: that of the generation where best_so_far
    was last raised."""
    best = cols["best_so_far"][-1]
    idx = int(np.flatnonzero(cols["best"] == best)[0]) if (cols["best"] == best).any() else -1
    return int(cols["successes"][idx])


def full_successes(cols: dict, episodes: int = 5) -> np.ndarray:
    """Indices of the run's generations whose best policy reached every goal (5 of 5; of
    ``episodes`` where a genome is examined more often)."""
    return np.flatnonzero(cols["successes"] >= episodes)


def worlds_of(job: Job) -> int:
    """Worlds a generation's fitness sums: ``arena.per_generation`` where the job trains on
    a distribution of them, else 1."""
    return max(1, int((job.config.get("arena") or {}).get("per_generation") or 0))


def episodes_of(job: Job) -> int:
    """Examinations a fitness sums: the arena's starts, times the worlds a generation."""
    starts = len((job.config.get("arena") or {}).get("starts") or [None] * 5)
    return starts * worlds_of(job)


def finals_of(job: Job) -> np.ndarray:
    """[runs]: each run's final best-so-far, in run order."""
    return np.array([c["best_so_far"][-1] for _, c in sorted(job.metrics.items())])


def time_to_full(job: Job) -> tuple[np.ndarray, np.ndarray]:
    """[runs] evaluations spent and [runs] bool reached, in run order: a run that reached
    5 of 5 spent the evaluations to the end of that generation, one that did not its whole
    budget (censored there)."""
    spent, reached = [], []
    episodes = episodes_of(job)
    for _, cols in sorted(job.metrics.items()):
        full = full_successes(cols, episodes)
        reached.append(full.size > 0)
        spent.append(cols["evaluations"][full[0]] if full.size else cols["evaluations"][-1])
    return np.array(spent, dtype=float), np.array(reached, dtype=bool)


def describe(finals, spent, reached) -> dict:
    """The columns a set of runs has (a condition, or a pool of conditions)."""
    finals = np.asarray(finals, dtype=float)
    m, t_low, t_high = stats.mean_ci(finals)
    boot_low, boot_high = stats.boot_mean_ci(finals)
    k, n = int(np.sum(reached)), len(finals)
    s_low, s_high = stats.wilson(k, n)
    e_low, e_high = stats.ert_ci(spent, reached)
    return {"runs": n, "final_mean": m, "boot_low": boot_low, "boot_high": boot_high,
            "t_low": t_low, "t_high": t_high, "median": float(np.median(finals)),
            "iqm": stats.iqm(finals), "success_rate": k / n, "success_low": s_low,
            "success_high": s_high, "ert": stats.ert(spent, reached), "ert_low": e_low,
            "ert_high": e_high}


def row_of(job: Job) -> dict:
    spent, reached = time_to_full(job)
    firsts = spent[reached]
    successes = [best_policy_successes(c) for c in job.metrics.values()]
    evals = int(min(c["evaluations"][-1] for c in job.metrics.values()))
    return {"arena": job.arena, "method": job.label, "evaluations": evals,
            **describe(finals_of(job), spent, reached),
            "runs_full_success": f"{int(reached.sum())}/{len(reached)}",
            "best_goal_share": float(np.mean(successes)) / episodes_of(job),
            "evals_to_full_success_median": int(np.median(firsts)) if firsts.size else None,
            "status": job.status}


def summary_rows(jobs: list[Job]) -> list[dict]:
    return [row_of(j) for j in sorted((j for j in jobs if j.metrics), key=_order)]


def _order(job: Job):
    rank = {"IBP": 0, "Isomap": 1, "KernelPCA": 2}.get(job.family, 3)
    return job.arena, rank, job.family, -(job.dim or 0), -job.sensors, job.label


def to_csv(rows: list[dict]) -> str:
    return tables.write_csv(rows, COLUMNS, FORMATS)


MARKDOWN_HEAD = ["arena", "method", "runs", "evals", "final fitness, mean (bootstrap 95%)",
                 "median", "IQM", "runs at 5/5 (Wilson 95%)", "ERT to 5/5 (bootstrap 95%)",
                 "status"]


def success_text(r: dict) -> str:
    return (f"{r['runs_full_success']} ({tables.num(r['success_low'], '.2f')} to "
            f"{tables.num(r['success_high'], '.2f')})")


def ert_text(r: dict) -> str:
    return tables.interval(r["ert"], r["ert_low"], r["ert_high"], ".0f")


def markdown_cells(r: dict) -> list[str]:
    return [r["arena"], r["method"], str(r["runs"]), str(r["evaluations"]),
            tables.interval(r["final_mean"], r["boot_low"], r["boot_high"]),
            tables.num(r["median"]), tables.num(r["iqm"]), success_text(r), ert_text(r),
            r["status"]]


def to_markdown(rows: list[dict]) -> str:
    return tables.markdown(MARKDOWN_HEAD, [markdown_cells(r) for r in rows])
