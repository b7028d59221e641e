"""The paper's three findings (SPEC) as contrasts between sets of conditions of one arena,
each tested for what it says, with a verdict.

``python -m embedrl.report`` writes them as ``contrasts.csv`` (and a table in ``report.md``)
for the sets its folder holds; ``docs/paper/findings.md`` reads its verdicts.  A set of
several conditions pools their runs, each run one sample (20 a condition in the grid, so
every condition weighs the same).  Per contrast (``report/stats.py`` has the methods):

- ``gap`` (left mean minus right mean) with Welch's interval (``welch_low``/``welch_high``);
- ``p_rank``: two-sided Mann-Whitney U on the runs' final fitness;
- ``prob_improvement`` = P(left run > right run) (ties count half), with its stratified
  bootstrap interval (``pi_low``/``pi_high``);
- the runs that reached 5 of 5 (``left_full``, ``right_full``), Fisher's exact test on those
  counts (``fisher_p``, not adjusted), each side's ERT to the first 5 of 5, and ``p_logrank``:
  the log-rank test of the evaluations to the first 5 of 5, runs that never got there
  censored at their budget (a claim of one set learning faster is a claim about this), and
  ``logrank_excess``: the left set's successes observed minus expected under the test's
  null, positive where the left set gets to 5 of 5 sooner;
- ``p_noninferior`` (the contrasts whose finding says a set *stays as high* as another:
  ``margin`` given): Welch's one-sided test that the left mean is above the right mean minus
  ``margin`` (``stats.noninferiority``), the non-inferiority half of two one-sided tests
  (Schuirmann 1987; Wellek, *Testing Statistical Hypotheses of Equivalence and
  Noninferiority*, 2010): a test of difference cannot carry a claim of no difference;
- ``p_holm``, ``p_logrank_holm``, ``p_noninferior_holm``: Holm's adjustment of ``p_rank``,
  ``p_logrank`` and ``p_noninferior`` together, one family of every test of the file (a
  contrast has two or three tests, and each counts: a verdict gets no second try at 0.05);
- ``verdict``, at 0.05 on the adjusted p-values, against the direction the finding states
  (``expect``: left ``below`` or ``above`` right): ``holds`` (final fitness differs that
  way, read from ``prob_improvement``), ``holds in speed only`` (final fitness not shown to
  differ, the time to 5 of 5 shown to, that way, read from ``logrank_excess``, not from
  the ERTs), ``reversed`` / ``reversed in speed`` (the other way), ``holds within the
  margin`` (final fitness not shown to differ, and shown not lower than the right's by
  ``margin`` or more), ``not shown`` (no test rejects: not evidence that the sets are
  alike).  A set alone (``every method
  learns``): ``holds`` where every run reached 5 of 5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats as scipy_stats

from embedrl.names import (
    LABELS,
    PAIRINGS,
    PAPER_DIMS,
    PAPER_SENSORS_IBP,
    PAPER_SENSORS_REDUCED,
    MethodId,
    in_paper_grid,
)
from embedrl.report import stats, tables
from embedrl.report.summary import finals_of, time_to_full
from embedrl.runs import Job

COLUMNS = ["arena", "finding", "left", "right", "expect", "left_runs", "right_runs",
           "left_mean", "right_mean", "gap", "welch_low", "welch_high", "p_rank", "p_holm",
           "prob_improvement", "pi_low", "pi_high", "left_full", "right_full", "fisher_p",
           "left_ert", "right_ert", "p_logrank", "logrank_excess", "p_logrank_holm", "margin",
           "p_noninferior", "p_noninferior_holm", "verdict"]
FORMATS = {k: ".4g" for k in ("p_rank", "p_holm", "fisher_p", "p_logrank", "p_logrank_holm",
                              "p_noninferior", "p_noninferior_holm")}
FORMATS |= {"left_ert": ".1f", "right_ert": ".1f", "logrank_excess": ".2f", "margin": ".2f"}
ALPHA = 0.05
# a contrast's tests (the non-inferiority one only where it has a margin)
TESTS = {"p_rank": "p_holm", "p_logrank": "p_logrank_holm",
         "p_noninferior": "p_noninferior_holm"}
# "stays high": not below the other set's mean by half of one goal's 0.1 or more (a run's
# fitness is about 0.1 a goal reached of the five: SPEC), i.e. fewer than half a goal an
# evaluation lost on average; far wider than the runs' spread at the ceiling, far narrower
# than the gap between a set that learns and one that does not (about 0.5)
MARGIN = 0.05
REDUCTIONS = ("isomap", "kpca")


@dataclass(frozen=True)
class Contrast:
    """``left`` against ``right`` in ``arena`` (each a label and its conditions), the
    finding stating that left is ``expect`` (below or above) right; with no ``right``, the
    set ``left`` alone (its runs and how many reached 5 of 5); ``margin``: the finding
    says left stays as high as right, tested as left's mean not ``margin`` or more below
    right's."""
    arena: str
    finding: str
    left: tuple[str, tuple[str, ...]]
    right: tuple[str, tuple[str, ...]] | None = None
    expect: str = "below"
    margin: float | None = None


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
        out.append(Contrast("two_obstacles", high, (m, (m,)),
                            (f"the other 2-dim (not {m})", others), expect="above",
                            margin=MARGIN))
    worse = "higher reduced dimensions do worse"
    higher = [d for d in PAPER_DIMS if d != 2]
    out += [Contrast("two_obstacles", worse, (f"{d}-dim", _reduced(d)), ("2-dim", two))
            for d in higher]
    for d in higher:    # each condition against the same method and sensors at 2 dims
        for m in _reduced(d):
            at_two = str(MethodId.parse(m).at_dim(2))
            out.append(Contrast("two_obstacles", worse, (m, (m,)), (at_two, (at_two,))))
    return out


def against(jobs: list[Job], label: str, expect: str = "above") -> list[Contrast]:
    """Each other condition of ``label``'s arena (or arenas) against it, expected ``expect``
    it (a tuned setting or a new embedding against a baseline); ``label`` ``base``: each
    variant (``Isomap.72.2+align``) against its base (``Isomap.72.2``) in its arena;
    ``raw``: each reduction (``Isomap.120.2+of360``) against the IBP over the same sonars'
    raw readings (``IBP.120``) in its arena."""
    done = sorted((j for j in jobs if j.metrics), key=lambda j: (j.arena, j.label))
    # the pairing rules are MethodId's: raw, the IBP over the sonars it reduces; base, the
    # condition it varies
    have = {(j.arena, j.label) for j in done}
    if label in PAIRINGS:
        rule = "against the raw sonars" if label == "raw" else "against its base"
        out = []
        for j in done:
            other = MethodId.parse(j.label).against(label)
            if other is not None and (j.arena, str(other)) in have:
                out.append(Contrast(j.arena, rule, (j.label, (j.label,)),
                                    (str(other), (str(other),)), expect=expect))
        return out
    arenas = {j.arena for j in done if j.label == label}
    return [Contrast(j.arena, f"against {label}", (j.label, (j.label,)), (label, (label,)),
                     expect=expect)
            for j in done if j.arena in arenas and j.label != label]


@dataclass(frozen=True)
class Pool:
    """The runs of a set of conditions: final fitness, evaluations spent to the first 5 of
    5 (or to the budget) and whether they got there, each [runs]."""
    label: str
    finals: np.ndarray
    spent: np.ndarray
    reached: np.ndarray

    @property
    def size(self) -> int:
        return self.finals.size


def pool(jobs: list[Job], arena: str, side: tuple[str, tuple[str, ...]]) -> Pool:
    """The runs of ``side``'s conditions among ``jobs`` (matched by label)."""
    by_name = {(j.arena, j.label or j.method): j for j in jobs if j.metrics}
    chosen = [by_name[(arena, n)] for n in side[1] if (arena, n) in by_name]
    if not chosen:
        return Pool(side[0], np.zeros(0), np.zeros(0), np.zeros(0, bool))
    times = [time_to_full(j) for j in chosen]
    return Pool(side[0], np.concatenate([finals_of(j) for j in chosen]),
                np.concatenate([t[0] for t in times]), np.concatenate([t[1] for t in times]))


def contrast_rows(jobs: list[Job], contrasts: list[Contrast] | None = None, *,
                  also: tuple[tuple[list[dict], dict[str, str]], ...] = ()) -> list[dict]:
    """A row for each contrast both of whose sets have runs among ``jobs`` (finished or
    not: a set pools what is there, and its ``*_runs`` say how much), Holm's adjustment
    over the rows returned, and each row's verdict.  ``also``: the page's other tables of
    tests, each (rows, {raw column: adjusted column}), adjusted in the same family."""
    rows = []
    for c in paper_contrasts() if contrasts is None else contrasts:
        left = pool(jobs, c.arena, c.left)
        right = pool(jobs, c.arena, c.right) if c.right else None
        if left.size == 0 or (right is not None and right.size == 0):
            continue
        row = dict.fromkeys(COLUMNS)
        row.update(arena=c.arena, finding=c.finding, left=left.label, left_runs=left.size,
                   left_mean=float(left.finals.mean()), left_full=int(left.reached.sum()),
                   left_ert=stats.ert(left.spent, left.reached))
        if right is not None:
            row.update(_compare(left, right), expect=c.expect)
            if c.margin is not None:
                row.update(margin=c.margin, p_noninferior=stats.noninferiority(
                    left.finals, right.finals, c.margin))
        rows.append(row)
    stats.holm_family([(rows, TESTS), *also])
    for row in rows:
        row["verdict"] = verdict(row)
    return rows


def _compare(left: Pool, right: Pool) -> dict:
    table = [[int(left.reached.sum()), int((~left.reached).sum())],
             [int(right.reached.sum()), int((~right.reached).sum())]]
    return {"right": right.label, "right_runs": right.size,
            "right_mean": float(right.finals.mean()),
            **stats.two_sets(left.finals, right.finals),
            "right_full": int(right.reached.sum()),
            "fisher_p": float(scipy_stats.fisher_exact(table).pvalue),
            "right_ert": stats.ert(right.spent, right.reached),
            "p_logrank": stats.logrank(left.spent, left.reached, right.spent, right.reached),
            "logrank_excess": stats.logrank_excess(left.spent, left.reached, right.spent,
                                                   right.reached)}


def verdict(row: dict) -> str:
    """What the row's tests carry of its finding (see the module's docstring)."""
    if row["right"] is None:
        return "holds" if row["left_full"] == row["left_runs"] else "not shown"
    want = -1 if row["expect"] == "below" else 1
    if row["p_holm"] is not None and row["p_holm"] < ALPHA and row["prob_improvement"] != 0.5:
        return "holds" if np.sign(row["prob_improvement"] - 0.5) == want else "reversed"
    if row.get("p_noninferior_holm") is not None and row["p_noninferior_holm"] < ALPHA:
        return "holds within the margin"
    p, excess = row["p_logrank_holm"], row["logrank_excess"]
    if p is not None and p < ALPHA and excess:
        faster = 1 if excess > 0 else -1              # left reaches 5 of 5 sooner
        return "holds in speed only" if faster == want else "reversed in speed"
    return "not shown"


def to_csv(rows: list[dict]) -> str:
    return tables.write_csv(rows, COLUMNS, FORMATS)


def to_markdown(rows: list[dict]) -> str:
    head = ["arena", "finding", "set", "runs", "mean", "at 5/5", "against", "runs", "mean",
            "at 5/5", "P(left > right) (95%)", "rank p (Holm)", "ERT left, right",
            "log-rank p (Holm)", "not worse by the margin: p (Holm)", "verdict"]
    cells = []
    for r in rows:
        against = [tables.MISSING_MD] * 9
        if r["right"] is not None:
            against = [r["right"], str(r["right_runs"]), tables.num(r["right_mean"]),
                       str(r["right_full"]),
                       tables.interval(r["prob_improvement"], r["pi_low"], r["pi_high"], ".2f"),
                       tables.pvalue(r["p_holm"]),
                       f"{tables.num(r['left_ert'], '.0f')}, {tables.num(r['right_ert'], '.0f')}",
                       tables.pvalue(r["p_logrank_holm"]),
                       tables.MISSING_MD if r.get("margin") is None else
                       f"{r['margin']:.2f}: {tables.pvalue(r['p_noninferior_holm'])}"]
        cells.append([r["arena"], r["finding"], r["left"], str(r["left_runs"]),
                      tables.num(r["left_mean"]), str(r["left_full"]), *against, r["verdict"]])
    return tables.markdown(head, cells)
