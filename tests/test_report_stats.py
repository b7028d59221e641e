"""The reports' statistics (report/stats.py) against hand-worked cases and invariants, the
verdicts of the findings, and the committed tables of docs/paper recomputed from
results/paper by independent code (numpy and the definitions, not the report's).

The committed tables were written on other machines: they are held to the digits they print
(6e-5 on a table's four decimals, 2e-3 relative on a p-value's four significant digits), some
ten orders above what another CPU's summation order moves in a mean or a rank statistic of
these sizes (1e-16 relative), so the recomputation passes on any machine."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from embedrl.report import stats
from embedrl.report.findings import verdict

ROOT = Path(__file__).resolve().parents[1]


def _bimodal(rng, n):
    """n finals like the grid's: most at a ceiling near 0.505, a few stuck near 0."""
    stuck = rng.random(n) < rng.uniform(0, 0.5)
    return np.where(stuck, rng.uniform(-0.01, 0.1, n), 0.505 + rng.uniform(-1e-3, 1e-3, n))


def test_the_bootstrap_interval_stays_inside_the_runs_where_students_does_not():
    rng = np.random.default_rng(1)
    outside_t = 0
    for _ in range(200):
        finals = _bimodal(rng, int(rng.integers(2, 40)))
        low, high = stats.boot_mean_ci(finals)
        assert finals.min() <= low <= finals.mean() <= high <= finals.max()
        _, t_low, t_high = stats.mean_ci(finals)
        outside_t += t_high > finals.max() or t_low < finals.min()
    assert outside_t > 20          # the reason for the bootstrap: Student's leaves the data


def test_the_bootstrap_is_seeded_and_its_band_is_per_column():
    finals = _bimodal(np.random.default_rng(2), 20)
    assert stats.boot_mean_ci(finals) == stats.boot_mean_ci(finals)
    ys = np.stack([finals, finals * 0.5, np.full(20, 0.3)], axis=1)
    low, high = stats.boot_band(ys)
    assert (low[2], high[2]) == pytest.approx((0.3, 0.3))  # a column that does not vary
    assert np.all(ys.min(axis=0) <= low) and np.all(high <= ys.max(axis=0))
    assert low[1] == pytest.approx(low[0] * 0.5, rel=0.05)


def test_the_bootstrap_interval_of_a_gap_against_resampling_by_hand():
    rng = np.random.default_rng(3)
    for _ in range(5):
        a, b = _bimodal(rng, int(rng.integers(5, 30))), _bimodal(rng, int(rng.integers(5, 30)))
        low, high = stats.boot_gap_ci(a, b)
        # independent: numpy's own resampling of each set, 20,000 times
        draws = np.random.default_rng(9)
        gaps = draws.choice(a, (20_000, a.size)).mean(1) - draws.choice(b, (20_000, b.size)).mean(1)
        spread = a.max() - a.min() + b.max() - b.min()
        assert low == pytest.approx(np.quantile(gaps, 0.025), abs=0.02 * spread + 1e-9)
        assert high == pytest.approx(np.quantile(gaps, 0.975), abs=0.02 * spread + 1e-9)
        assert a.min() - b.max() <= low <= high <= a.max() - b.min()
    assert stats.boot_gap_ci(np.full(4, 0.5), np.full(3, 0.2)) == pytest.approx((0.3, 0.3))
    assert stats.boot_gap_ci([0.1, 0.3], [0.0, 0.2]) == stats.boot_gap_ci([0.1, 0.3], [0.0, 0.2])


def test_median_and_iqm_hand_worked():
    # 8 runs: a quarter (2) cut from each end, the IQM the mean of 2, 3, 4, 5
    assert stats.iqm(np.arange(8.0)) == pytest.approx(3.5)
    values = np.array([0.0] * 5 + [0.5] * 15)     # 20 runs: cut 5 each end -> ten at 0.5
    assert stats.iqm(values) == pytest.approx(0.5)


def test_wilson_hand_worked():
    # 17 of 20: p = 0.85, z = 1.959964; centre (p + z^2 / 2n) / (1 + z^2 / n),
    # half z sqrt(p (1 - p) / n + z^2 / 4n^2) / (1 + z^2 / n)
    z, n, p = 1.959963984540054, 20, 0.85
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    assert stats.wilson(17, 20) == pytest.approx((centre - half, centre + half))
    low, high = stats.wilson(20, 20)
    assert high == pytest.approx(1.0) and low == pytest.approx(n / (n + z * z))


def test_ert_by_coco_definition():
    # runs reaching 5 of 5 at 100 and 300 evaluations, two more stopped at 1,000 without:
    # (100 + 300 + 1000 + 1000) / 2 successes
    spent, ok = np.array([100.0, 300.0, 1000.0, 1000.0]), np.array([True, True, False, False])
    assert stats.ert(spent, ok) == 1200.0
    low, high = stats.ert_ci(spent, ok)
    assert 100 <= low <= 1200 <= high
    assert high == math.inf        # a resample of the two failures alone has no success
    assert stats.ert(spent, np.zeros(4, bool)) == math.inf
    assert stats.ert_ci(spent, np.zeros(4, bool)) == (math.inf, math.inf)
    every = np.array([10.0, 20.0, 30.0])
    low, high = stats.ert_ci(every, np.ones(3, bool))
    assert 10 <= low <= 20 <= high <= 30            # every run succeeds: their mean


def test_probability_of_improvement_is_the_share_of_pairs():
    # a = (0.1, 0.5), b = (0.5, 0.3): pairs 0.1<0.5, 0.1<0.3, 0.5=0.5 (half), 0.5>0.3
    point, low, high = stats.prob_improvement([0.1, 0.5], [0.5, 0.3])
    assert point == pytest.approx((0 + 0 + 0.5 + 1) / 4)
    assert 0 <= low <= point <= high <= 1
    rng = np.random.default_rng(3)
    for _ in range(50):            # rliable's point estimate, and the bootstrap's statistic
        a, b = np.round(_bimodal(rng, 12), 2), np.round(_bimodal(rng, 9), 2)
        pairs = np.mean([(x > y) + 0.5 * (x == y) for x in a for y in b])
        assert stats.prob_improvement(a, b)[0] == pytest.approx(pairs)
        assert stats.pairwise_improvement(a, b) == pytest.approx(pairs)


def test_the_share_above_each_level_is_rlables_score_distributions_exactly():
    """The profiles' fast share against rliable's own (``np.vectorize`` of its
    ``run_score_deviation``), on many shapes, with scores on the levels (ties) and between."""
    from rliable import library

    from embedrl.report.distributions import share_above
    rng = np.random.default_rng(5)
    for case in range(200):
        shape = [(int(rng.integers(1, 30)), 1), (int(rng.integers(1, 30)), 3),
                 (int(rng.integers(1, 30)),)][case % 3]
        taus = np.linspace(-0.05, 0.52, int(rng.integers(2, 130)))
        scores = rng.choice(np.concatenate([taus, rng.uniform(-0.1, 0.6, 20)]), size=shape)
        assert np.array_equal(share_above(scores, taus), library.score_distributions(scores, taus))
    assert share_above(np.array([[0.0], [0.1], [0.2]]), np.array([0.0, 0.1])).tolist() == \
        [2 / 3, 1 / 3]


def test_rank_test_hand_worked():
    # 3 against 3, no ties, every a below every b: U = 0, exact two-sided p = 2 / C(6, 3)
    assert stats.rank_test([1, 2, 3], [4, 5, 6]) == pytest.approx(2 / 20)
    assert stats.rank_test([0.5] * 4, [0.5] * 3) == 1.0       # nothing to tell apart


def test_logrank_hand_worked():
    # A's events at 1 and 2, B's at 3 and 4, no censoring. At t=1: 4 at risk, 2 of A,
    # E_A = 1/2, V = 2*2*1*3 / (4^2 * 3) = 1/4; t=2: 3 at risk, 1 of A, E_A = 1/3,
    # V = 1*2*1*2 / (3^2 * 2) = 2/9; later A has no one at risk. O_A = 2.
    chi2 = (2 - 0.5 - 1 / 3) ** 2 / (0.25 + 2 / 9)
    from scipy.stats import chi2 as chi2_dist
    p = stats.logrank([1, 2], [True, True], [3, 4], [True, True])
    assert p == pytest.approx(chi2_dist.sf(chi2, 1))
    assert stats.logrank([5, 5], [False, False], [5, 5], [False, False]) is None
    # a's successes: 2 observed; expected 1/2 at t=1 (2 of 4 at risk) and 1/3 at t=2
    assert stats.logrank_excess([1, 2], [True, True], [3, 4], [True, True]) == \
        pytest.approx(2 - 0.5 - 1 / 3)
    assert stats.logrank_excess([3, 4], [True, True], [1, 2], [True, True]) == \
        pytest.approx(-(2 - 0.5 - 1 / 3))
    assert stats.logrank_excess([5, 5], [False, False], [5, 5], [False, False]) is None


def test_logrank_excess_against_scipys_signed_statistic():
    """scipy's logrank statistic is a's (O - E) / sqrt(V): the same sign on every case,
    and (O - E)^2 / V the chi-square behind lifelines' p-value."""
    from scipy.stats import CensoredData, chi2
    from scipy.stats import logrank as scipy_logrank
    rng = np.random.default_rng(51)
    for _ in range(200):
        na, nb = rng.integers(2, 25, size=2)
        spent_a = rng.integers(1, 40, na).astype(float)
        spent_b = rng.integers(1, 40, nb).astype(float)
        ok_a, ok_b = rng.random(na) < rng.random(), rng.random(nb) < rng.random()
        if not (ok_a.any() or ok_b.any()):
            continue
        ref = scipy_logrank(CensoredData(uncensored=spent_a[ok_a], right=spent_a[~ok_a]),
                            CensoredData(uncensored=spent_b[ok_b], right=spent_b[~ok_b]))
        excess = stats.logrank_excess(spent_a, ok_a, spent_b, ok_b)
        if abs(ref.statistic) > 1e-9:
            assert np.sign(excess) == np.sign(ref.statistic)
        assert chi2.sf(ref.statistic ** 2, 1) == pytest.approx(
            stats.logrank(spent_a, ok_a, spent_b, ok_b), rel=1e-6, abs=1e-12)


def test_noninferiority_hand_worked():
    # [1, 3] against [2, 2, 2]: gap 0, Welch's standard error sqrt(2 / 2) = 1 on 1 degree of
    # freedom (the constant set adds none): Cauchy's tail, P(T > t) = 1/2 - arctan(t) / pi
    assert stats.noninferiority([1, 3], [2, 2, 2], 1.0) == pytest.approx(0.25)
    assert stats.noninferiority([1, 3], [2, 2, 2], 0.0) == pytest.approx(0.5)
    assert stats.noninferiority([1, 3], [3, 3, 3], 1.0) == pytest.approx(0.5)
    # neither set varies: the gap is known, inside the margin or not
    assert stats.noninferiority([0.5] * 3, [0.5] * 4, 0.05) == 0.0
    assert stats.noninferiority([0.4] * 3, [0.5] * 4, 0.05) == 1.0


def test_holm_hand_worked_and_missing_values_stay_out():
    # sorted 0.01, 0.03, 0.04 times 3, 2, 1: 0.03, 0.06, 0.04 -> monotone 0.03, 0.06, 0.06
    assert stats.holm([0.01, None, 0.04, 0.03]) == pytest.approx([0.03, None, 0.06, 0.06])
    assert stats.holm([None, None]) == [None, None]


def _row(**kw):
    base = {"right": "b", "expect": "below", "p_holm": 1.0, "prob_improvement": 0.5,
            "p_logrank_holm": 1.0, "logrank_excess": 0.0, "left_ert": 100.0,
            "right_ert": 100.0}
    return base | kw


@pytest.mark.parametrize("row, expected", [
    (_row(p_holm=0.01, prob_improvement=0.2), "holds"),
    (_row(p_holm=0.01, prob_improvement=0.8), "reversed"),
    (_row(p_logrank_holm=0.001, logrank_excess=-3.0), "holds in speed only"),
    (_row(p_logrank_holm=0.001, logrank_excess=3.0), "reversed in speed"),
    # the direction is the log-rank statistic's, not the ERTs': here they disagree
    (_row(p_logrank_holm=0.001, logrank_excess=-3.0, left_ert=40.0), "holds in speed only"),
    (_row(p_holm=0.2, p_logrank_holm=0.2, logrank_excess=-3.0), "not shown"),
    (_row(expect="above", p_holm=0.01, prob_improvement=0.8), "holds"),
    (_row(p_holm=None, p_logrank_holm=None), "not shown"),
    # a margin's test: not worse by the margin, where no test of difference rejects
    (_row(expect="above", p_noninferior_holm=0.01), "holds within the margin"),
    (_row(expect="above", p_noninferior_holm=0.2), "not shown"),
    # a difference shown first: worse is worse, whatever the margin says
    (_row(expect="above", p_holm=0.01, prob_improvement=0.3, p_noninferior_holm=0.01),
     "reversed"),
    (_row(expect="above", p_noninferior_holm=0.01, p_logrank_holm=0.001, logrank_excess=3.0),
     "holds within the margin"),
    ({"right": None, "left_full": 20, "left_runs": 20}, "holds"),
    ({"right": None, "left_full": 19, "left_runs": 20}, "not shown"),
])
def test_verdicts(row, expected):
    assert verdict(row) == expected


# --- the committed tables, recomputed from results/paper -------------------------------

def _csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _runs(arena, method):
    """Per run (final best-so-far, evaluations to the first 5 of 5 or to the end, reached)
    from the job's metrics.csv, read here with the csv module alone."""
    rows = _csv(ROOT / "results/paper" / arena / method / "seed0/metrics.csv")
    by_run = {}
    for r in rows:
        by_run.setdefault(int(r["run"]), []).append(r)
    out = []
    for _, gens in sorted(by_run.items()):
        full = [float(g["evaluations"]) for g in gens if float(g["successes"]) >= 5]
        out.append((float(gens[-1]["best_so_far"]), full[0] if full else
                    float(gens[-1]["evaluations"]), bool(full)))
    return out


def test_the_paper_summary_recomputed_from_its_runs():
    table = _csv(ROOT / "docs/paper/summary.csv")
    assert len(table) == 84
    for row in table:
        runs = _runs(row["arena"], row["method"])
        finals = np.array([f for f, _, _ in runs])
        lo, hi = float(row["boot_low"]), float(row["boot_high"])
        assert round(finals.min(), 4) <= lo <= hi <= round(finals.max(), 4), row["method"]
        assert float(row["median"]) == pytest.approx(np.median(finals), abs=6e-5)
        middle = np.sort(finals)[5:15]                       # 20 runs: the middle half
        assert float(row["iqm"]) == pytest.approx(middle.mean(), abs=6e-5)
        k = sum(ok for _, _, ok in runs)
        rate = float(row["success_rate"])
        assert rate == pytest.approx(k / len(runs), abs=1e-4)
        assert float(row["success_low"]) <= rate <= float(row["success_high"])
        expected = sum(s for _, s, _ in runs) / k if k else math.inf
        ert = float(row["ert"])
        assert ert == pytest.approx(expected, rel=0.02) if k else ert == math.inf


def test_the_paper_contrasts_rank_tests_and_holm_recomputed():
    """Each round's contrasts.csv from results/paper with other code: scipy's rank test and
    its log-rank test (lifelines makes the file's), Holm by hand over both columns as one
    family with the non-inferiority tests (scipy's Welch test of the left set shifted by
    the margin; statsmodels makes the file's), and each verdict's direction from the signed
    log-rank statistic."""
    from scipy.stats import CensoredData, mannwhitneyu, ttest_ind
    from scipy.stats import logrank as scipy_logrank

    from embedrl.report.findings import paper_contrasts
    table = {(r["arena"], r["left"], r["right"]): r
             for r in _csv(ROOT / "docs/paper/contrasts.csv")}
    ps, signs = [], {}
    for c in paper_contrasts():
        if c.right is None:
            continue
        row = table[(c.arena, c.left[0], c.right[0])]
        a = [run for m in c.left[1] for run in _runs(c.arena, m)]
        b = [run for m in c.right[1] for run in _runs(c.arena, m)]
        fa, fb = [f for f, _, _ in a], [f for f, _, _ in b]
        p = 1.0 if np.ptp(fa + fb) == 0 else mannwhitneyu(fa, fb, alternative="two-sided").pvalue
        assert float(row["p_rank"]) == pytest.approx(p, rel=2e-3, abs=1e-12), row
        censored = [CensoredData(uncensored=[s for _, s, ok in side if ok],
                                 right=[s for _, s, ok in side if not ok]) for side in (a, b)]
        ref = scipy_logrank(*censored)
        # the file's spent evaluations are the generation's; _runs reads the same column
        assert float(row["p_logrank"]) == pytest.approx(ref.pvalue, rel=2e-3, abs=1e-12), row
        signs[row["left"], row["right"]] = np.sign(ref.statistic)
        assert np.sign(float(row["logrank_excess"])) == np.sign(ref.statistic), row
        ps += [(float(row["p_rank"]), float(row["p_holm"])),
               (float(row["p_logrank"]), float(row["p_logrank_holm"]))]
        if c.margin is not None:        # H0: left's mean at least the margin below right's
            ref = ttest_ind(np.add(fa, c.margin), fb, equal_var=False, alternative="greater")
            assert float(row["margin"]) == c.margin
            assert float(row["p_noninferior"]) == pytest.approx(ref.pvalue, rel=2e-3,
                                                                abs=1e-12), row
            ps.append((float(row["p_noninferior"]), float(row["p_noninferior_holm"])))
    assert len(ps) == 2 * 22 + 2        # 22 contrasts of two sets; 2 with a margin
    # Holm by hand over the file's 46 p-values: the i-th smallest times (m - i), monotone
    m, running, order = len(ps), 0.0, sorted(range(len(ps)), key=lambda i: ps[i][0])
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * ps[i][0]))
        assert ps[i][1] == pytest.approx(running, rel=2e-3, abs=1e-12)
    # a verdict in speed goes the log-rank statistic's way (left expected below: slower)
    for (left, right), sign in signs.items():
        verdict = table[next(k for k in table if k[1:] == (left, right))]["verdict"]
        if verdict == "holds in speed only":
            assert sign < 0, (left, right)


def test_fault_tables_from_rows_hand_worked(tmp_path):
    from embedrl.report.robustness import contrast_rows, main, summary_rows
    from embedrl.runs import ROBUSTNESS_COLUMNS, write_rows
    fit = {("IBP.6", 0.0): [0.4, 0.5, 0.6], ("IBP.6", 0.1): [0.2, 0.2, 0.3],
           ("IBP.6+noise0.05", 0.0): [0.1, 0.1, 0.1], ("IBP.6+noise0.05", 0.1): [0.3, 0.3, 0.3]}
    rows = [{"method": m, "arena": "one_obstacle", "run": r, "kind": "dead", "level": lv,
             "fitness": f, "successes": 0.0, "draws": 5}
            for (m, lv), fs in fit.items() for r, f in enumerate(fs)]
    summary = {(r["method"], r["level"]): r for r in summary_rows(rows, "dead")}
    a0, a1 = summary[("IBP.6", 0.0)], summary[("IBP.6", 0.1)]
    assert a0["mean"] == pytest.approx(0.5) and a1["kept"] == pytest.approx(0.7 / 3 / 0.5)
    # the mean falls from 0.5 to 0.2333, past half (0.25), by 0.1 of the way in linear
    # interpolation: 0.1 * (0.5 - 0.25) / (0.5 - 0.2333)
    assert a0["half_at"] == pytest.approx(0.1 * 0.25 / (0.5 - 0.7 / 3))
    assert 0.4 <= a0["boot_low"] <= 0.5 <= a0["boot_high"] <= 0.6
    (c0, c1) = contrast_rows(rows, "dead")
    assert (c0["method"], c0["against"], c0["level"]) == ("IBP.6+noise0.05", "IBP.6", 0.0)
    # at 0: every 0.1 below 0.4 to 0.6; at 0.1: 0.3 above 0.2 in 6 pairs, tied in 3
    assert c0["prob_improvement"] == 0.0
    assert c1["prob_improvement"] == pytest.approx((6 + 0.5 * 3) / 9)
    path = tmp_path / "robustness.csv"
    write_rows(path, rows, ROBUSTNESS_COLUMNS)
    main([str(path), "--out", str(tmp_path / "out"), "--stem", "grid"])
    assert (tmp_path / "out/grid_contrasts.csv").is_file()
    assert (tmp_path / "out/grid.md").read_text().count("\n") == 4     # head, rule, 2 methods


def test_the_collections_variance_split_is_the_balanced_anova_one():
    # balanced one-way design: REML's between and within variances are the ANOVA moment
    # estimators (within = MSW, between = (MSB - MSW) / n) whenever MSB > MSW
    from embedrl.report.collections import variance_components
    rng = np.random.default_rng(4)
    groups = [rng.normal(loc, 1.0, size=20) for loc in (0.0, 1.5, -0.7, 2.2, 0.4)]
    k, n = len(groups), 20
    means = np.array([g.mean() for g in groups])
    msw = sum(((g - g.mean()) ** 2).sum() for g in groups) / (k * (n - 1))
    msb = n * ((means - means.mean()) ** 2).sum() / (k - 1)
    between, within = variance_components(groups)
    assert np.isclose(within, msw, rtol=1e-4) and np.isclose(between, (msb - msw) / n, rtol=1e-3)
    # no spread between collections: nothing is theirs
    same = [rng.normal(0.0, 1.0, size=20) for _ in range(5)]
    for g in same:
        g -= g.mean()
    between, within = variance_components(same)
    assert between / (between + within) < 1e-3          # REML stops near the boundary


def test_kendalls_w_is_one_for_one_ranking_and_low_for_reversed_ones():
    from embedrl.report.collections import base_and_collection, kendall_w
    agree = np.array([[3.0, 2.0, 1.0, 0.5]] * 5)
    assert kendall_w(agree)[0] == 1.0
    split = np.array([[3.0, 2.0, 1.0, 0.5], [0.5, 1.0, 2.0, 3.0]] * 2)
    assert kendall_w(split)[0] == 0.0
    assert base_and_collection("Isomap.72.2+collect3") == ("Isomap.72.2", 3)
    assert base_and_collection("KernelPCA.72.2") == ("KernelPCA.72.2", 0)


def test_a_collections_conditions_are_told_apart_by_kruskal_wallis_with_holm():
    # worked by hand: groups {1,2,3} and {4,5,6} give H = 12/42 (6**2/3 + 15**2/3) - 21 = 27/7,
    # p = chi2(1).sf(27/7) = 0.0495; {1,3,5} and {2,4,6} give H = 3/7, p = 0.5127; Holm over
    # the two: 2 x 0.0495 = 0.0990 and max(0.0990, 0.5127)
    from embedrl.report.collections import means
    found = {("a", "A"): {0: np.array([1.0, 2, 3]), 1: np.array([1.0, 3, 5])},
             ("a", "B"): {0: np.array([4.0, 5, 6]), 1: np.array([2.0, 4, 6])}}
    rows = {(r["method"], r["collection"]): r for r in means(found)}
    assert len(rows) == 4
    assert np.isclose(rows[("A", 0)]["p_kruskal"], 0.04953, atol=1e-5)
    assert np.isclose(rows[("B", 1)]["p_kruskal"], 0.51269, atol=1e-5)
    assert np.isclose(rows[("A", 0)]["p_holm"], 0.09907, atol=1e-5)
    assert np.isclose(rows[("A", 1)]["p_holm"], 0.51269, atol=1e-5)
    first = rows[("A", 0)]
    assert first["mean"] == 2.0 and 1.0 <= first["low"] <= 2.0 <= first["high"] <= 3.0


def test_on_four_worlds_a_generation_every_goal_is_twenty():
    from embedrl.report.summary import episodes_of, row_of
    from embedrl.runs import Job
    cols = {"evaluations": np.array([12, 24, 36]), "best": np.array([1.0, 2.0, 3.0]),
            "best_so_far": np.array([1.0, 2.0, 3.0]), "successes": np.array([5, 12, 20])}
    starts = [[10.9, 2.0, 3.14]] * 5

    def job(per_generation):
        config = {"arena": {"starts": starts, "per_generation": per_generation}}
        return Job(Path("x"), "a", "IBP.6", "IBP", 6, None, 36, config, {0: cols})

    assert episodes_of(job(0)) == 5 and episodes_of(job(4)) == 20
    one, four = row_of(job(0)), row_of(job(4))
    assert one["evals_to_full_success_median"] == 12          # 5 of 5 at the first
    assert four["evals_to_full_success_median"] == 36         # 20 of 20 only at the third
    assert four["best_goal_share"] == 1.0 and one["best_goal_share"] == 4.0


def test_holm_over_a_page_hand_worked(tmp_path):
    from embedrl.config import UserError
    from embedrl.report.holm import page_rows
    (tmp_path / "a.csv").write_text("arena,method,p_rank,p_holm\nx,A,0.01,0.02\nx,B,0.04,0.04\n"
                                    "x,C,,\n")
    (tmp_path / "b.csv").write_text("method,collection,p_kruskal\nD,3,0.03\nE,3,0.03\n")
    rows = page_rows([str(tmp_path / "a.csv"), f"{tmp_path / 'b.csv'}:p_kruskal:collection"])
    # Holm over 3: 0.01 x 3 = 0.03; 0.03 x 2 = 0.06; 0.04 x 1, raised to the 0.06 before it
    assert [r["label"] for r in rows] == ["x | A", "x | B", "collection 3"]  # one test
    assert [r["p_holm_page"] for r in rows] == pytest.approx([0.03, 0.06, 0.06])
    assert [r["p_holm_file"] for r in rows] == [0.02, 0.04, None]
    with pytest.raises(UserError, match="no column 'p_rank'; its columns are method, "
                       "collection, p_kruskal"):
        page_rows([str(tmp_path / "b.csv")])


TRANSFER = [("results/paper", "docs/generalization/transfer.csv",
             "docs/generalization/transfer_contrasts.csv", 56),
            ("results/generalization", "docs/generalization/experiment_transfer.csv",
             "docs/generalization/experiment_contrasts.csv", 13)]


@pytest.mark.parametrize(("runs_dir", "summary", "contrasts", "conditions"), TRANSFER)
def test_the_transfer_tables_recomputed_from_their_runs(runs_dir, summary, contrasts,
                                                        conditions):
    # from the committed rows of each run in each held-out world, with the csv module,
    # numpy and scipy alone
    from scipy.stats import mannwhitneyu
    per_run: dict = {}
    outcomes: dict = {}
    for r in _csv(ROOT / runs_dir / "transfer_runs.csv"):
        key = (r["arena"], r["method"])
        per_run.setdefault(key, {}).setdefault(int(r["run"]), []).append(float(r["fitness"]))
        got = outcomes.setdefault(key, [0, 0])
        got[0] += int(r["goals"])
        got[1] += int(r["starts"])
    means = {k: np.array([np.mean(v[run]) for run in sorted(v)]) for k, v in per_run.items()}
    table = _csv(ROOT / summary)
    assert len(table) == conditions == len(means)
    for row in table:
        runs = means[(row["arena"], row["method"])]
        assert int(row["runs"]) == runs.size == 20 and int(row["worlds"]) == 100
        assert float(row["mean"]) == pytest.approx(runs.mean(), abs=6e-5)
        assert round(runs.min(), 4) <= float(row["boot_low"]) <= float(row["mean"]) \
            <= float(row["boot_high"]) <= round(runs.max(), 4)
        goals, starts = outcomes[(row["arena"], row["method"])]
        assert float(row["goal_share"]) == pytest.approx(goals / starts, abs=6e-5)
    ps = []
    for row in _csv(ROOT / contrasts):
        a = means[(row["arena"], row["method"])]
        b = means[(row["against_arena"], row["against"])]
        assert float(row["gap"]) == pytest.approx(a.mean() - b.mean(), abs=6e-5)
        assert float(row["boot_low"]) <= float(row["gap"]) <= float(row["boot_high"])
        p = mannwhitneyu(a, b, alternative="two-sided").pvalue
        assert float(row["p_rank"]) == pytest.approx(p, rel=2e-3), row
        ps.append((float(row["p_rank"]), float(row["p_holm"])))
    m, running, order = len(ps), 0.0, sorted(range(len(ps)), key=lambda i: ps[i][0])
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * ps[i][0]))
        assert ps[i][1] == pytest.approx(running, rel=2e-3)
