"""The paper's three findings (SPEC) as numbers: each put as contrasts between sets of
conditions of one arena, the gap in final fitness with Welch's 95 % interval and the runs
that reached 5 of 5 goals counted, with Fisher's exact test on those counts.

``python -m embedrl.report`` writes them as ``contrasts.csv`` (and a table in ``report.md``)
for the sets its folder holds; ``docs/paper/findings.md`` quotes them.  A set of several
conditions pools their runs, each run one sample: its mean is the mean over its runs (20
a condition in the grid, so every condition weighs the same), and the gap's interval is
Welch's on the two pools.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from embedrl.cache import csv_text
from embedrl.report.collect_runs import Job
from embedrl.report.names import (
    LABELS,
    PAPER_DIMS,
    PAPER_SENSORS_IBP,
    PAPER_SENSORS_REDUCED,
    in_paper_grid,
)
from embedrl.report.summary import finals_of, full_successes, gap_ci

COLUMNS = ["arena", "finding", "left", "right", "left_runs", "right_runs", "left_mean",
           "right_mean", "gap", "gap_low", "gap_high", "left_full", "right_full", "fisher_p"]
REDUCTIONS = ("isomap", "kpca")


@dataclass(frozen=True)
class Contrast:
    """``left`` against ``right`` in ``arena`` (each a label and its conditions); with no
    ``right``, the set ``left`` alone (its runs and how many reached 5 of 5)."""
    arena: str
    finding: str
    left: tuple[str, tuple[str, ...]]
    right: tuple[str, tuple[str, ...]] | None = None


def _reduced(dim: int) -> tuple[str, ...]:
    """The grid's reductions to ``dim`` (Table I: not 6 sensors to 10 dims)."""
    return tuple(f"{LABELS[e]}.{s}.{dim}" for e in REDUCTIONS for s in PAPER_SENSORS_REDUCED
                 if in_paper_grid(e, s, dim))


def paper_contrasts() -> list[Contrast]:
    """The contrasts of SPEC's findings, in the paper's grid (Table I)."""
    two = _reduced(2)
    well = ("2-dim Isomap, KernelPCA 6.2 / 12.2",
            tuple(m for m in two if m.startswith("Isomap.")) + ("KernelPCA.6.2", "KernelPCA.12.2"))
    many = ("IBP.72", "IBP.24", "IBP.12")
    every = tuple(f"IBP.{s}" for s in PAPER_SENSORS_IBP) + tuple(
        m for d in PAPER_DIMS for m in _reduced(d))
    out = [Contrast("empty", "every method learns", ("every method", every))]
    learns = "Isomap to 2 dims and KernelPCA 6.2 / 12.2 do well, IBP with many sensors behind"
    out.append(Contrast("one_obstacle", learns, ("IBP with 72, 24, 12 sensors", many), well))
    out += [Contrast("one_obstacle", learns, (m, (m,)), well) for m in many]
    high = "Isomap 6.2 and 12.2 stay high"
    for m in ("Isomap.6.2", "Isomap.12.2"):
        others = tuple(c for c in two if c != m)
        out.append(Contrast("two_obstacles", high, (m, (m,)), ("the other 2-dim", others)))
    worse = "higher reduced dimensions do worse"
    higher = [d for d in PAPER_DIMS if d != 2]
    out += [Contrast("two_obstacles", worse, (f"{d}-dim", _reduced(d)), ("2-dim", two))
            for d in higher]
    for d in higher:    # each condition against the same method and sensors at 2 dims
        for m in _reduced(d):
            at_two = m.rsplit(".", 1)[0] + ".2"
            out.append(Contrast("two_obstacles", worse, (m, (m,)), (at_two, (at_two,))))
    return out


def reached_full(job: Job) -> np.ndarray:
    """[runs] bool: whether the run's generations ever had a policy at 5 of 5 goals."""
    return np.array([full_successes(c).size > 0 for _, c in sorted(job.metrics.items())])


def contrast_rows(jobs: list[Job], contrasts: list[Contrast] | None = None) -> list[dict]:
    """A row for each contrast both of whose sets have runs among ``jobs`` (finished or
    not: a set pools what is there, and its ``*_runs`` say how much)."""
    by_name = {(j.arena, j.label or j.method): j for j in jobs if j.metrics}
    rows = []
    for c in paper_contrasts() if contrasts is None else contrasts:
        sides = [_pool(by_name, c.arena, names) for _, names in filter(None, (c.left, c.right))]
        if any(finals.size == 0 for finals, _ in sides):
            continue
        (lf, lfull), *rest = sides
        row = {"arena": c.arena, "finding": c.finding, "left": c.left[0],
               "right": c.right[0] if c.right else "", "left_runs": lf.size,
               "left_mean": float(lf.mean()), "left_full": int(lfull.sum())}
        row.update({k: "" for k in COLUMNS if k not in row})
        if rest:
            (rf, rfull), = rest
            gap, low, high = gap_ci(lf, rf)
            table = [[int(lfull.sum()), int((~lfull).sum())],
                     [int(rfull.sum()), int((~rfull).sum())]]
            row.update(right_runs=rf.size, right_mean=float(rf.mean()), gap=gap, gap_low=low,
                       gap_high=high, right_full=int(rfull.sum()),
                       fisher_p=float(stats.fisher_exact(table).pvalue))
        rows.append(row)
    return rows


def _pool(by_name: dict, arena: str, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    jobs = [by_name[(arena, n)] for n in names if (arena, n) in by_name]
    if not jobs:
        return np.zeros(0), np.zeros(0, bool)
    return (np.concatenate([finals_of(j) for j in jobs]),
            np.concatenate([reached_full(j) for j in jobs]))


def to_csv(rows: list[dict]) -> str:
    return csv_text([{k: (f"{v:.4g}" if k == "fisher_p" and v != "" else
                          f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()}
                     for r in rows], COLUMNS)


def to_markdown(rows: list[dict]) -> str:
    head = ["arena", "finding", "set", "runs", "mean", "at 5/5", "against", "runs", "mean",
            "at 5/5", "gap (Welch 95% CI)", "Fisher p"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        against = [r["right"], str(r["right_runs"]), _num(r["right_mean"]),
                   str(r["right_full"]),
                   f"{r['gap']:+.3f} ({r['gap_low']:+.3f} to {r['gap_high']:+.3f})"
                   if r["right"] else "", f"{r['fisher_p']:.2g}" if r["right"] else ""]
        lines.append("| " + " | ".join([r["arena"], r["finding"], r["left"],
                                         str(r["left_runs"]), _num(r["left_mean"]),
                                         str(r["left_full"]), *against]) + " |")
    return "\n".join(lines) + "\n"


def _num(value) -> str:
    return f"{value:.3f}" if value != "" else ""
