"""The embeddings comparison's choice of jobs and its cut at one budget (hand-made jobs)."""

from pathlib import Path

import numpy as np
import pytest

from embedrl.report.embeddings import chosen
from embedrl.report.select import cut
from embedrl.runs import Job, parse_method


def _job(arena, method, evals_per_gen=12, generations=30, root="a"):
    family, sensors, dim = parse_method(method)
    evals = np.arange(1, generations + 1) * evals_per_gen
    cols = {"evaluations": evals.astype(float), "best_so_far": evals / 1000.0,
            "best": evals / 1000.0, "successes": np.zeros(generations)}
    return Job(Path(root) / arena / method, arena, method, family, sensors, dim, 1000, {},
               {0: cols, 1: {k: v.copy() for k, v in cols.items()}})


def test_a_job_is_cut_at_the_generation_that_reaches_the_budget():
    short = cut(_job("one_obstacle", "Isomap.72.2"), 250)
    for cols in short.metrics.values():
        # 12 evaluations a generation: the 21st reaches 252, the first >= 250
        assert cols["evaluations"][-1] == 252 and len(cols["evaluations"]) == 21
        assert cols["best_so_far"][-1] == 0.252
    assert short.status == "finished"
    assert cut(_job("one_obstacle", "Isomap.72.2", generations=10), 250).status == "running"


def test_the_comparison_takes_two_dims_from_72_and_24_sonars_in_the_obstacle_arenas():
    jobs = [_job("one_obstacle", "pca.72.2"), _job("two_obstacles", "umap.24.2"),
            _job("one_obstacle", "Autoencoder.72.2+native"),
            _job("empty", "Isomap.72.2"),                  # not an obstacle arena
            _job("one_obstacle", "Isomap.72.5"),           # 5 dims
            _job("one_obstacle", "Isomap.12.2"),           # 12 sonars
            _job("one_obstacle", "IBP.72"),                # no reduction
            _job("one_obstacle", "Isomap.72.2+noise0.05"),  # evolved under faults
            _job("one_obstacle", "pca.72.2", root="b")]    # the same condition again
    kept = [(j.arena, j.method, j.path.parts[0]) for j in chosen(jobs, 250)]
    assert kept == [("one_obstacle", "pca.72.2", "a"), ("two_obstacles", "umap.24.2", "a"),
                    ("one_obstacle", "Autoencoder.72.2+native", "a")]


def _finals_job(arena, method, finals):
    """A job of one generation whose runs end at ``finals`` (12 evaluations)."""
    family, sensors, dim = parse_method(method)
    metrics = {run: {"evaluations": np.array([252.0]), "best_so_far": np.array([f]),
                     "best": np.array([f]), "successes": np.array([5.0 if f > 0.5 else 0.0])}
               for run, f in enumerate(finals)}
    return Job(Path("a") / arena / method, arena, method, family, sensors, dim, 250, {},
               metrics)


def test_a_native_job_stands_beside_its_line_job_with_welchs_interval():
    from embedrl.report.embeddings import native_pairs, native_rows
    line = _finals_job("two_obstacles", "Autoencoder.72.2", [0.504, 0.504])
    native = _finals_job("two_obstacles", "Autoencoder.72.2+native", [0.104, 0.304])
    lonely = _finals_job("one_obstacle", "Autoencoder.24.2+native", [0.5, 0.5])
    pairs = native_pairs([line, native, lonely, _finals_job("one_obstacle", "pca.72.2", [0.1])])
    assert [(a.method, b.method) for a, b in pairs] == [("Autoencoder.72.2",
                                                         "Autoencoder.72.2+native")]
    (row,) = native_rows(pairs)
    # by hand: gap 0.204 - 0.504 = -0.3; the line runs do not vary, so Welch's standard
    # error is sqrt(0.02 / 2) = 0.1 on 1 degree of freedom, t(0.975, 1) = 12.7062
    assert row["gap"] == pytest.approx(-0.3)
    assert row["welch_low"] == pytest.approx(-0.3 - 1.27062, abs=1e-4)
    assert row["welch_high"] == pytest.approx(-0.3 + 1.27062, abs=1e-4)
    # every native run (0.104, 0.304) below every line run (0.504): P(native > line) = 0.
    # The rank test, by hand: U = 0 against its mean n1 n2 / 2 = 2; with the line's tie its
    # variance is n1 n2 / 12 (n + 1 - (2^3 - 2) / (n (n - 1))) = 4/12 (5 - 1/2) = 1.5, so
    # with the continuity correction z = (2 - 0.5) / sqrt(1.5) and p = 2 (1 - Phi(z))
    from math import erf, sqrt
    z = 1.5 / sqrt(1.5)
    assert row["prob_improvement"] == 0.0
    assert row["p_rank"] == pytest.approx(2 * (1 - 0.5 * (1 + erf(z / sqrt(2)))))
    assert row["p_holm"] == row["p_rank"]                   # the only pair: Holm changes nothing
    assert row["native_mean"] == pytest.approx(0.204) and row["line_mean"] == 0.504
    assert row["line_runs_full_success"] == "2/2" and row["native_runs_full_success"] == "0/2"


def test_families_pool_their_conditions_and_face_isomap():
    from embedrl.report.embeddings import correlation_rows, family_rows
    jobs = [_finals_job("one_obstacle", "Isomap.72.2", [0.504, 0.504]),
            _finals_job("two_obstacles", "Isomap.24.2", [0.504, 0.1]),
            _finals_job("one_obstacle", "lle.72.2", [0.0, 0.1, 0.2])]
    rows = {r["family"]: r for r in family_rows(jobs)}
    iso, lle = rows["Isomap"], rows["lle"]
    assert (iso["conditions"], iso["runs"], iso["runs_full_success"]) == (2, 4, "3/4")
    assert iso.get("p_rank") is None                     # the reference itself
    # lle's 3 runs against Isomap's 4 (0.504, 0.504, 0.504, 0.1): of the 12 pairs only 0.2
    # against 0.1 is above (0.1 against 0.1 a tie, half): (1 + 0.5) / 12
    assert lle["prob_improvement"] == pytest.approx(1.5 / 12)
    assert lle["runs"] == 3 and lle["p_holm"] == lle["p_rank"]      # one test in the file
    table = [{"family": f, "trustworthiness": t, "continuity": c, "final_mean": m}
             for f, t, c, m in [("a", 0.9, 0.9, 0.5), ("b", 0.8, 0.7, 0.4),
                                ("c", 0.7, 0.8, 0.1), ("d", 0.6, 0.6, 0.2)]]
    rho = {(r["measure"], r["left_out"]): r for r in correlation_rows(table)}
    # ranks of trustworthiness 4 3 2 1 against fitness 4 3 1 2: 1 - 6 (0 + 0 + 1 + 1) / 60
    assert rho[("trustworthiness", None)]["spearman"] == pytest.approx(0.8)
    assert rho[("trustworthiness", "c")]["spearman"] == pytest.approx(1.0)
    assert rho[("trustworthiness", "c")]["conditions"] == 3
