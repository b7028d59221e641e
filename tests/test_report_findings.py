"""The paper's findings as contrasts (report.findings): the gap's Welch interval and
Fisher's exact test against hand-worked values, pooling, sets the folder lacks, and the
contrasts' conditions against the paper's grid."""

from pathlib import Path

import numpy as np
import pytest

from embedrl.names import in_paper_grid
from embedrl.report.findings import Contrast, contrast_rows, paper_contrasts
from embedrl.runs import Job, parse_method


def _job(arena, method, finals, full):
    """A job whose runs end at ``finals``, the runs in ``full`` having reached 5 of 5."""
    family, sensors, dim = parse_method(method)
    runs = {r: {"evaluations": np.array([12.0, 24.0]), "best": np.array([0.0, f]),
                "best_so_far": np.array([0.0, f]),
                "successes": np.array([0.0, 5.0 if r in full else 4.0])}
            for r, f in enumerate(finals)}
    return Job(Path(arena) / method, arena, method, family, sensors, dim, 24, {}, runs)


def test_gap_and_fisher_hand_worked():
    jobs = [_job("one_obstacle", "IBP.72", [0.5, 0.5, 0.5, 0.1], {0, 1, 2}),
            _job("one_obstacle", "Isomap.72.2", [0.5, 0.1, 0.1, 0.1], {0})]
    c = Contrast("one_obstacle", "f", ("IBP.72", ("IBP.72",)), ("Isomap.72.2", ("Isomap.72.2",)))
    (row,) = contrast_rows(jobs, [c])
    # means 0.4 and 0.2, sample variances 0.04 each: Welch's standard error sqrt(0.02), 6
    # degrees of freedom, t(0.975, 6) = 2.447 from a table
    assert row["gap"] == pytest.approx(0.2)
    assert row["welch_low"] == pytest.approx(0.2 - 2.447 * 0.02 ** 0.5, abs=1e-4)
    assert row["welch_high"] == pytest.approx(0.2 + 2.447 * 0.02 ** 0.5, abs=1e-4)
    # 3 of 4 against 1 of 4 at 5 of 5: hypergeometric C(4,a) C(4,4-a) / C(8,4) = 1, 16, 36,
    # 16, 1 over 70 for a = 0..4; as or less likely than a = 3: (1 + 16 + 16 + 1) / 70
    assert (row["left_full"], row["right_full"]) == (3, 1)
    assert row["fisher_p"] == pytest.approx(34 / 70)


def test_the_rank_and_log_rank_tests_are_one_holm_family():
    """Two contrasts, two tests each: four p-values adjusted together (Holm: the i-th
    smallest times 4 - i, kept monotone), not two families of two."""
    jobs = [_job("one_obstacle", "IBP.72", [0.5] * 6 + [0.1] * 2, set(range(6))),
            _job("one_obstacle", "IBP.24", [0.1] * 8, set()),
            _job("one_obstacle", "Isomap.72.2", [0.1] * 6 + [0.5] * 2, {6, 7})]
    right = ("Isomap.72.2", ("Isomap.72.2",))
    rows = contrast_rows(jobs, [Contrast("one_obstacle", "f", ("IBP.72", ("IBP.72",)), right),
                                Contrast("one_obstacle", "f", ("IBP.24", ("IBP.24",)), right)])
    raw = [(r, key) for r in rows for key in ("p_rank", "p_logrank")]
    order = sorted(raw, key=lambda rk: rk[0][rk[1]])
    running = 0.0
    for i, (row, key) in enumerate(order):
        running = max(running, min(1.0, (4 - i) * row[key]))
        adjusted = row["p_holm" if key == "p_rank" else "p_logrank_holm"]
        assert adjusted == pytest.approx(running)
    # IBP.72's runs got to 5 of 5 sooner than chance would give (6 of 8 against 2 of 8, at
    # the same evaluation): observed 6, expected 8 * 8 / 16 = 4
    assert rows[0]["logrank_excess"] == pytest.approx(2.0)
    assert rows[1]["logrank_excess"] == pytest.approx(-1.0)   # 0 observed, 2 * 8 / 16 expected


def test_a_margin_adds_its_non_inferiority_test_to_the_family():
    """A contrast with a margin carries a third test, in the same family: five p-values
    for two contrasts, Holm over the five; and a set shown not worse by the margin, where
    no test of difference rejects, holds within it."""
    ceiling = [0.5, 0.49, 0.5, 0.51, 0.5, 0.49, 0.5, 0.51]
    jobs = [_job("two_obstacles", "Isomap.6.2", ceiling, set(range(8))),
            _job("two_obstacles", "Isomap.24.2", ceiling[::-1], set(range(8))),
            _job("two_obstacles", "IBP.72", [0.1] * 8, set())]
    rows = contrast_rows(jobs, [
        Contrast("two_obstacles", "high", ("Isomap.6.2", ("Isomap.6.2",)),
                 ("Isomap.24.2", ("Isomap.24.2",)), expect="above", margin=0.05),
        Contrast("two_obstacles", "f", ("IBP.72", ("IBP.72",)),
                 ("Isomap.24.2", ("Isomap.24.2",)))])
    assert rows[1]["p_noninferior"] is None and rows[1]["p_noninferior_holm"] is None
    # the same runs: gap 0, sd 0.0076 a side, Welch's t = 0.05 / 0.0038 = 13.2 on 14 df,
    # far in the tail (about 1e-9); with the margin 0 it is 0.5
    assert 1e-10 < rows[0]["p_noninferior"] < 1e-8
    raw = [(r, k) for r in rows for k in ("p_rank", "p_logrank", "p_noninferior")
           if r[k] is not None]
    assert len(raw) == 5
    running = 0.0
    for i, (row, key) in enumerate(sorted(raw, key=lambda rk: rk[0][rk[1]])):
        running = max(running, min(1.0, (5 - i) * row[key]))
        assert row[{"p_rank": "p_holm", "p_logrank": "p_logrank_holm",
                    "p_noninferior": "p_noninferior_holm"}[key]] == pytest.approx(running)
    assert rows[0]["verdict"] == "holds within the margin"
    assert rows[1]["verdict"] == "holds"


def test_a_set_pools_its_conditions_runs_and_absent_sets_give_no_row():
    jobs = [_job("two_obstacles", "Isomap.72.2", [0.5, 0.5], {0, 1}),
            _job("two_obstacles", "Isomap.24.2", [0.3, 0.3], set()),
            _job("two_obstacles", "Isomap.72.10", [0.1, 0.3], set())]
    rows = {(r["left"], r["right"]): r for r in contrast_rows(jobs)}
    pooled = rows[("10-dim", "2-dim")]
    assert (pooled["left_runs"], pooled["right_runs"]) == (2, 4)
    assert pooled["right_mean"] == pytest.approx(0.4) and pooled["gap"] == pytest.approx(-0.2)
    assert pooled["right_full"] == 2
    assert ("Isomap.72.10", "Isomap.72.2") in rows
    assert ("Isomap.24.10", "Isomap.24.2") not in rows        # no 10-dim job from 24
    assert not any(r["arena"] == "one_obstacle" for r in rows.values())
    assert ("Isomap.6.2", "the other 2-dim") not in rows      # Isomap.6.2 has no job


def test_the_contrasts_name_the_paper_grid_and_every_method_of_it():
    embedding = {"IBP": "identity", "Isomap": "isomap", "KernelPCA": "kpca"}
    named = {m for c in paper_contrasts() for side in (c.left, c.right) if side
             for m in side[1]}
    for method in named:
        family, sensors, dim = parse_method(method)
        assert in_paper_grid(embedding[family], sensors, dim or 2), method
    (every,) = [c for c in paper_contrasts() if c.arena == "empty"]
    assert len(set(every.left[1])) == 28 == len(named)


def test_against_a_baseline_and_each_variant_against_its_base():
    from embedrl.report.findings import against
    jobs = [_job("one_obstacle", m, [0.5, 0.4], {0}) for m in
            ("Isomap.72.2", "Isomap.72.2+align", "Isomap.24.2", "Isomap.24.2+raw", "IBP.6")]
    jobs.append(_job("two_obstacles", "Isomap.72.2+align", [0.5], {0}))    # no base there
    pairs = {(c.arena, c.left[0], c.right[0], c.expect) for c in against(jobs, "base")}
    assert pairs == {("one_obstacle", "Isomap.72.2+align", "Isomap.72.2", "above"),
                     ("one_obstacle", "Isomap.24.2+raw", "Isomap.24.2", "above")}
    lefts = [c.left[0] for c in against(jobs, "IBP.6", "below")]
    assert sorted(lefts) == sorted(["Isomap.72.2", "Isomap.72.2+align", "Isomap.24.2",
                                    "Isomap.24.2+raw"])
    assert {c.expect for c in against(jobs, "IBP.6", "below")} == {"below"}


def test_only_keeps_the_listed_methods_and_arenas_and_names_what_is_missing():
    from embedrl.config import UserError
    from embedrl.report.select import only
    jobs = [_job("one_obstacle", "IBP.6", [0.5], set()), _job("empty", "IBP.6", [0.5], set()),
            _job("one_obstacle", "IBP.72", [0.5], set())]
    kept = only(jobs, "IBP.6", "one_obstacle")
    assert [(j.arena, j.method) for j in kept] == [("one_obstacle", "IBP.6")]
    with pytest.raises(UserError, match="--methods: no job of IBP.9; there are IBP.6, IBP.72"):
        only(jobs, "IBP.9")
