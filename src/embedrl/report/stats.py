"""The reports' statistics, each from the library made for it.

A run's final fitness is bounded and bimodal (most runs at the arena's ceiling, a few stuck
near zero), so the reports describe a condition by statistics that need no normal
approximation: the median and the interquartile mean (rliable), a percentile bootstrap
interval of the mean (scipy.stats.bootstrap: a percentile of resampled means, so it never
leaves the runs' range), the share of runs that reached 5 of 5 goals with Wilson's interval
(scipy.stats.binomtest), and the time to learn as COCO's expected running time (ERT) with a
bootstrap interval over runs.  Two sets are compared by Mann-Whitney's rank test
(scipy.stats), the probability of improvement P(X > Y) with its bootstrap interval
(rliable), and a log-rank test on the evaluations to the first 5 of 5 (lifelines), the runs
that never got there censored at their budget; a file's p-values are adjusted together by
Holm's method (statsmodels).  Student's and Welch's t-intervals (``mean_ci``, ``gap_ci``)
are kept for the columns that always had them, named for what they are.

Every bootstrap is seeded (``SEED``): a report drawn twice writes the same numbers.
"""

from __future__ import annotations

import contextlib
import math
import warnings

import numpy as np
from scipy import stats

SEED = 0            # every bootstrap of the reports
RESAMPLES = 10_000  # per interval (scipy's default is 9,999)
LEVEL = 0.95


def mean_ci(values, level: float = LEVEL) -> tuple[float, float, float]:
    """Mean and Student-t interval over runs (a single run: the value itself).  It assumes
    a normal mean, which bounded, bimodal finals are not: the reports keep it as
    ``t_low``/``t_high`` beside the bootstrap's ``boot_low``/``boot_high``."""
    values = np.asarray(values, dtype=float)
    m = float(values.mean())
    if len(values) < 2:
        return m, m, m
    half = float(stats.t.ppf(0.5 + level / 2, len(values) - 1) * values.std(ddof=1)
                 / np.sqrt(len(values)))
    return m, m - half, m + half


def gap_ci(finals, reference, level: float = LEVEL) -> tuple[float, float, float]:
    """Mean of ``finals`` minus mean of ``reference``, and Welch's interval of that
    difference (0 wide where neither set varies)."""
    a, b = np.asarray(finals, dtype=float), np.asarray(reference, dtype=float)
    gap = float(a.mean() - b.mean())
    if len(a) < 2 or len(b) < 2 or a.var() == b.var() == 0:   # scipy's would be nan
        return gap, gap, gap
    with warnings.catch_warnings():     # a set of equal finals (runs at the ceiling)
        warnings.simplefilter("ignore", RuntimeWarning)   # is a variance of 0, not a loss
        ci = stats.ttest_ind(a, b, equal_var=False).confidence_interval(level)
    return gap, float(ci.low), float(ci.high)


def noninferiority(finals, reference, margin: float) -> float:
    """The one-sided p-value of Welch's test that the mean of ``finals`` is above the mean of
    ``reference`` minus ``margin`` (H0: it is ``margin`` or more below): small where
    ``finals`` is shown not worse than ``reference`` by ``margin`` or more, the half of two
    one-sided tests a claim of "stays as high" needs (statsmodels' ``ttest_ind``).  Where
    neither set varies the gap is known: 0 if it is above ``-margin``, else 1."""
    # lazy: statsmodels, loaded only here
    from statsmodels.stats.weightstats import ttest_ind

    a, b = np.asarray(finals, dtype=float), np.asarray(reference, dtype=float)
    if a.var() == b.var() == 0:
        return 0.0 if a.mean() - b.mean() > -margin else 1.0
    return float(ttest_ind(a, b, alternative="larger", usevar="unequal", value=-margin)[1])


def _rng(seed: int | None) -> np.random.Generator:
    return np.random.default_rng(SEED if seed is None else seed)


@contextlib.contextmanager
def seeded_rliable(seed: int | None = None):
    """rliable's bootstraps draw from numpy's global generator (their ``random_state`` is
    handed to arch, whose draws rliable does not use): seed it for the call, and give the
    caller's state back after it.  arch's warning about ``random_state`` is silenced."""
    state = np.random.get_state()
    np.random.seed(SEED if seed is None else seed)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)
            yield np.random.RandomState(SEED if seed is None else seed)
    finally:
        np.random.set_state(state)


def boot_mean_ci(values, seed: int | None = None, level: float = LEVEL) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of ``values`` [n] (inside their range)."""
    values = np.asarray(values, dtype=float)
    if values.size < 2 or np.ptp(values) == 0:        # every resample is these runs
        return float(values[0]), float(values[0])
    res = stats.bootstrap((values,), np.mean, n_resamples=RESAMPLES, confidence_level=level,
                          method="percentile", random_state=_rng(seed))
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def boot_gap_ci(a, b, seed: int | None = None, level: float = LEVEL) -> tuple[float, float]:
    """Percentile bootstrap interval of mean(``a``) - mean(``b``) (each [runs], resampled on
    its own: the runs of two conditions are independent)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if min(a.size, b.size) < 2 or np.ptp(a) == np.ptp(b) == 0:   # every resample the same
        return float(a.mean() - b.mean()), float(a.mean() - b.mean())
    res = stats.bootstrap((a, b), lambda x, y, axis=-1: x.mean(axis) - y.mean(axis),
                          n_resamples=RESAMPLES, confidence_level=level, method="percentile",
                          random_state=_rng(seed))
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def boot_band(ys, seed: int | None = None, level: float = LEVEL) -> tuple[np.ndarray, np.ndarray]:
    """[n] low and high: the percentile bootstrap interval of the mean over runs of each
    column of ``ys`` [runs, n] (the curves' bands), resampling whole runs."""
    ys = np.asarray(ys, dtype=float)
    if ys.shape[0] < 2:
        return ys[0].copy(), ys[0].copy()
    with warnings.catch_warnings():     # a column where every run is equal is not an error
        warnings.simplefilter("ignore")
        res = stats.bootstrap((ys,), np.mean, axis=0, n_resamples=2000, batch=500,
                              confidence_level=level, method="percentile",
                              random_state=_rng(seed))
    low, high = res.confidence_interval.low, res.confidence_interval.high
    flat = np.ptp(ys, axis=0) == 0
    return np.where(flat, ys[0], low), np.where(flat, ys[0], high)


def iqm(values) -> float:
    """Interquartile mean: the mean of the middle 50 % of the runs (rliable)."""
    # lazy: rliable, loaded only here
    from rliable import metrics
    return float(metrics.aggregate_iqm(np.asarray(values, dtype=float)[:, None]))


def wilson(successes: int, n: int, level: float = LEVEL) -> tuple[float, float]:
    """Wilson's score interval of a share of ``successes`` in ``n`` runs."""
    ci = stats.binomtest(int(successes), int(n)).proportion_ci(level, method="wilson")
    return float(ci.low), float(ci.high)


def ert(spent, success) -> float:
    """Expected running time (COCO): all evaluations spent by all runs (to their first
    success, or to the budget) over the number of successes; inf with none."""
    spent, success = np.asarray(spent, dtype=float), np.asarray(success, dtype=bool)
    return float(spent.sum() / success.sum()) if success.any() else math.inf


def ert_ci(spent, success, seed: int | None = None,
           level: float = LEVEL) -> tuple[float, float]:
    """Percentile bootstrap interval of the ERT over runs (resampled with replacement).
    The bootstrap runs on successes per evaluation, 1 / ERT, which is finite where a
    resample has no success; a percentile interval maps through a monotone function, so
    this is the ERT's own percentile interval, its high end inf where some 2.5 % of the
    resamples have no success."""
    spent, success = np.asarray(spent, dtype=float), np.asarray(success, dtype=float)
    if not success.any():
        return math.inf, math.inf
    if spent.size < 2 or (np.ptp(spent) == 0 and np.ptp(success) == 0):
        value = ert(spent, success)
        return value, value
    res = stats.bootstrap((success, spent), lambda s, e, axis=-1: s.sum(axis) / e.sum(axis),
                          paired=True, vectorized=True, n_resamples=RESAMPLES,
                          confidence_level=level, method="percentile",
                          random_state=_rng(seed))
    low, high = res.confidence_interval.low, res.confidence_interval.high
    return (float(1 / high) if high > 0 else math.inf), (float(1 / low) if low > 0 else math.inf)


def rank_test(a, b) -> float:
    """Two-sided Mann-Whitney U test of two sets of finals: its p-value (1 where every run
    of both sets has the same value: nothing to tell them apart)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if np.ptp(np.concatenate([a, b])) == 0:
        return 1.0
    return float(stats.mannwhitneyu(a, b, alternative="two-sided").pvalue)


def pairwise_improvement(x, y, axis: int = -1):
    """P(X > Y) + P(X = Y) / 2 over every pair of an element of ``x`` and one of ``y``
    along ``axis`` (vectorized: the bootstrap's statistic; rliable's point estimate is the
    same number, from Mann-Whitney's U)."""
    x, y = np.moveaxis(np.asarray(x), axis, -1), np.moveaxis(np.asarray(y), axis, -1)
    greater = (x[..., :, None] > y[..., None, :]).mean(axis=(-2, -1))
    equal = (x[..., :, None] == y[..., None, :]).mean(axis=(-2, -1))
    return greater + 0.5 * equal


def prob_improvement(a, b, seed: int | None = None,
                     level: float = LEVEL) -> tuple[float, float, float]:
    """P(X > Y) + P(X = Y) / 2 for a run X of ``a`` and a run Y of ``b`` (rliable's
    ``probability_of_improvement``), and its percentile bootstrap interval, each set
    resampled on its own (scipy: rliable's own bootstrap calls the rank test once a
    resample, 2 s a pair, and draws from numpy's global generator)."""
    # lazy: rliable, loaded only here
    from rliable import metrics
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    point = float(metrics.probability_of_improvement(x[:, None], y[:, None]))
    if min(len(x), len(y)) < 2 or np.ptp(np.concatenate([x, y])) == 0:
        return point, point, point
    res = stats.bootstrap((x, y), pairwise_improvement, n_resamples=RESAMPLES, batch=1000,
                          confidence_level=level, method="percentile", random_state=_rng(seed))
    return point, float(res.confidence_interval.low), float(res.confidence_interval.high)


def logrank(spent_a, success_a, spent_b, success_b) -> float:
    """Log-rank test (lifelines) of the evaluations to the first 5 of 5 of two sets, runs
    without one censored at what they spent; None where neither set has a success."""
    # lazy: lifelines, loaded only here
    from lifelines.statistics import logrank_test
    if not (np.any(success_a) or np.any(success_b)):
        return None
    result = logrank_test(np.asarray(spent_a, float), np.asarray(spent_b, float),
                          event_observed_A=np.asarray(success_a, bool),
                          event_observed_B=np.asarray(success_b, bool))
    p = float(result.p_value)
    return None if math.isnan(p) else p


def logrank_excess(spent_a, success_a, spent_b, success_b) -> float | None:
    """Set a's observed minus expected successes under the log-rank test's null (both sets
    reach 5 of 5 at the same rate): positive where a gets there sooner, the sign a speed
    verdict reads.  None where neither set has a success.

    Written here because lifelines' ``logrank_test`` returns only the chi-square and its
    p-value, which carry no direction; at each time t with d successes, a expects
    d * n_a(t) / n(t) of them, n the runs still at risk (those that spent at least t)."""
    spent = np.concatenate([np.asarray(spent_a, float), np.asarray(spent_b, float)])
    success = np.concatenate([np.asarray(success_a, bool), np.asarray(success_b, bool)])
    in_a = np.arange(spent.size) < np.asarray(spent_a).size
    if not success.any():
        return None
    expected = 0.0
    for t in np.unique(spent[success]):
        at_risk = spent >= t
        events = success & (spent == t)
        expected += events.sum() * (at_risk & in_a).sum() / at_risk.sum()
    return float((success & in_a).sum() - expected)


def holm(pvalues: list) -> list:
    """Holm's step-down adjustment (statsmodels) of the p-values that are there; a missing
    one (None) stays missing and does not count in the family."""
    # lazy: statsmodels, loaded only here
    from statsmodels.stats.multitest import multipletests
    present = [i for i, p in enumerate(pvalues) if p is not None]
    out: list = [None] * len(pvalues)
    if present:
        adjusted = multipletests([pvalues[i] for i in present], method="holm")[1]
        for i, p in zip(present, adjusted, strict=True):
            out[i] = float(p)
    return out


def holm_family(tables: list[tuple[list[dict], dict[str, str]]]) -> None:
    """Holm's adjustment over every p-value of ``tables`` as one family: each is (rows,
    {raw column: adjusted column}); the adjusted p-values are written into the rows (a
    missing raw p-value stays out of the family and its adjusted one stays missing)."""
    keys = [(row, raw, adjusted) for rows, columns in tables for raw, adjusted in columns.items()
            for row in rows]
    for (row, _, adjusted), p in zip(keys, holm([row.get(raw) for row, raw, _ in keys]),
                                     strict=True):
        row[adjusted] = p


def holm_columns(rows: list[dict], columns: dict[str, str]) -> None:
    """``holm_family`` of one table: ``rows``' p-values in ``columns`` as one family."""
    holm_family([(rows, columns)])


def two_sets(a, b) -> dict:
    """``a`` against ``b`` (each [runs] final fitness): the gap of the means with Welch's
    interval, the rank test's p-value and the probability of improvement with its
    interval; the keys every report's comparison columns take their values from."""
    gap, low, high = gap_ci(a, b)
    pi, pi_low, pi_high = prob_improvement(a, b)
    return {"gap": gap, "welch_low": low, "welch_high": high, "p_rank": rank_test(a, b),
            "prob_improvement": pi, "pi_low": pi_low, "pi_high": pi_high}
