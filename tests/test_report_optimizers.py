"""The optimizers comparison: which jobs it takes, its gap column, and its figures (hand-made
jobs)."""

from pathlib import Path

import numpy as np
import pytest

from embedrl.config import UserError
from embedrl.report.optimizers import chosen, gap_figure, main, rows_of
from embedrl.runs import Job, parse_method


def _job(arena, method, es="cma", final=0.3, root="a", generations=30):
    family, sensors, dim = parse_method(method)
    evals = np.arange(1, generations + 1) * 12.0
    cols = [{"evaluations": evals, "best_so_far": np.linspace(0, final + d, generations),
             "best": np.linspace(0, final + d, generations), "successes": np.zeros(generations)}
            for d in (-0.01, 0.01)]
    config = {"es": {"kind": es}} if es != "old" else {"es": {"x0": 0.5}}
    return Job(Path(root) / arena / method, arena, method, family, sensors, dim, 1000, config,
               dict(enumerate(cols)))


def test_the_comparison_takes_the_four_inputs_under_each_optimizer_in_the_obstacle_arenas():
    jobs = [_job("one_obstacle", "IBP.72"), _job("one_obstacle", "IBP.72+pgpe", "pgpe"),
            _job("two_obstacles", "Isomap.72.2+cem", "cem"),
            _job("one_obstacle", "IBP.6", "old"),             # written before es had a kind
            _job("empty", "IBP.72"),                          # not an obstacle arena
            _job("one_obstacle", "IBP.12"),                   # not one of the four inputs
            _job("one_obstacle", "Isomap.72.2+noise0.05"),    # evolved under faults
            _job("one_obstacle", "IBP.72+pgpe", "cma"),       # the name and es disagree
            _job("one_obstacle", "IBP.72", root="b")]         # the same condition again
    kept = [(inp, es, j.arena, j.path.parts[0]) for inp, es, j in chosen(jobs, 250)]
    assert kept == [("IBP.72", "cma", "one_obstacle", "a"), ("IBP.72", "pgpe", "one_obstacle", "a"),
                    ("Isomap.72.2", "cem", "two_obstacles", "a"),
                    ("IBP.6", "cma", "one_obstacle", "a")]


def test_the_gap_is_the_inputs_final_fitness_minus_isomaps_under_the_same_optimizer():
    jobs = [_job("one_obstacle", "IBP.72", final=0.2),
            _job("one_obstacle", "Isomap.72.2", final=0.5),
            _job("one_obstacle", "IBP.72+pgpe", "pgpe", final=0.45)]
    rows = {(r["input"], r["es"]): r for r in rows_of(chosen(jobs, 250), [Path("a")])}
    # each job's two runs end at final -/+ 0.01 (at the 21st generation of 12 evaluations)
    assert rows[("IBP.72", "cma")]["evaluations"] == 252
    ibp = rows[("IBP.72", "cma")]["final_mean"]
    assert rows[("IBP.72", "cma")]["gap_to_isomap"] == pytest.approx(
        ibp - rows[("Isomap.72.2", "cma")]["final_mean"])
    # by hand: both climb linearly to their final over 30 generations, cut after 21
    assert rows[("IBP.72", "cma")]["gap_to_isomap"] == pytest.approx((0.2 - 0.5) * 20 / 29)
    assert rows[("IBP.72", "pgpe")]["gap_to_isomap"] is None   # no Isomap.72.2 under pgpe
    # Welch by hand: each side two runs at m -/+ d (d = 0.01 * 20/29), sample variance 2 d^2,
    # standard error sqrt(2 d^2 / 2 + 2 d^2 / 2) = sqrt(2) d, 2 degrees of freedom
    d, t975_2 = 0.01 * 20 / 29, 4.302652729911275
    row = rows[("IBP.72", "cma")]
    assert row["welch_high_isomap"] - row["gap_to_isomap"] == pytest.approx(t975_2 * 2 ** 0.5 * d)
    assert row["gap_to_isomap"] - row["welch_low_isomap"] == pytest.approx(t975_2 * 2 ** 0.5 * d)
    assert rows[("Isomap.72.2", "cma")]["welch_low_isomap"] is None   # the reference itself
    assert rows[("IBP.72", "pgpe")]["welch_low_isomap"] is None
    # IBP.72 under pgpe against IBP.72 under cma: both runs of pgpe above both of cma's
    assert row["gap_to_cma"] is None and rows[("IBP.72", "pgpe")]["prob_improvement_cma"] == 1.0
    # two rank tests against Isomap.72.2 (IBP.72 under cma only) and one against cma: Holm
    # over a family of one is the p itself
    assert row["p_holm_isomap"] == row["p_rank_isomap"]
    gap_figure(list(rows.values()))


def test_a_contrast_the_page_names_is_the_one_made():
    from embedrl.report.optimizers import columns, to_markdown
    from embedrl.report.select import Against
    jobs = [_job("one_obstacle", "IBP.72", final=0.2), _job("one_obstacle", "IBP.6", final=0.4),
            _job("one_obstacle", "Isomap.72.2", final=0.5),
            _job("one_obstacle", "IBP.6+pgpe", "pgpe", final=0.1)]
    told = (Against("input", "IBP.72"),)             # against the raw sonars; no es contrast
    rows = {(r["input"], r["es"]): r for r in rows_of(chosen(jobs, 250), [Path("a")], told)}
    # by hand, as above: each climbs linearly to its final over 30 generations, cut after 21
    assert rows[("IBP.6", "cma")]["gap_to_ibp"] == pytest.approx((0.4 - 0.2) * 20 / 29)
    assert rows[("Isomap.72.2", "cma")]["gap_to_ibp"] == pytest.approx((0.5 - 0.2) * 20 / 29)
    assert rows[("IBP.72", "cma")]["gap_to_ibp"] is None          # the reference itself
    assert rows[("IBP.6", "pgpe")]["gap_to_ibp"] is None          # no IBP.72 under pgpe
    assert "gap_to_isomap" not in rows[("IBP.6", "cma")] and "gap_to_cma" not in columns(told)
    head = to_markdown(list(rows.values()), told).splitlines()[0]
    assert "P(> IBP.72, same es)" in head and "cma); rank p" not in head


def test_the_gap_interval_is_welchs_on_unequal_runs():
    from embedrl.report.stats import gap_ci
    # a: 3 runs, mean 2, sample variance 1; b: 2 runs, mean 0, sample variance 2
    gap, lo, hi = gap_ci([1.0, 2.0, 3.0], [-1.0, 1.0])
    va, vb = 1 / 3, 2 / 2
    df = (va + vb) ** 2 / (va ** 2 / 2 + vb ** 2 / 1)                # 16/9 / (19/18) = 32/19
    assert gap == 2.0 and df == pytest.approx(32 / 19)
    from scipy import stats
    assert hi - gap == pytest.approx(stats.t.ppf(0.975, df) * (va + vb) ** 0.5)
    assert gap_ci([0.5] * 4, [0.5] * 3) == (0.0, 0.0, 0.0)          # nothing varies


def test_a_folder_without_the_jobs_is_one_line(tmp_path):
    with pytest.raises(UserError, match="no job of IBP.72"):
        main([str(tmp_path), "--out", str(tmp_path / "out")])
