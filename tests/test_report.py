"""The report on small synthetic multirun folders: numbers against hand-worked values,
a missing job, a failed job, a partly written metrics.csv, a plugin embedding."""

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from embedrl.report.stats import mean_ci
from embedrl.runs import find_jobs

HEADER = "run,generation,evaluations,best,mean,worst,best_so_far,sigma,successes\n"


def make_job(root, arena, method, runs_rows, max_evals, runs=None, cut=False):
    folder = root / arena / method / "seed0"
    folder.mkdir(parents=True)
    cfg = {"method": method, "arena": {"name": arena}, "max_evals": max_evals,
           "runs": runs or len(runs_rows)}
    (folder / "config.yaml").write_text(yaml.safe_dump(cfg))
    lines = [HEADER]
    n_gen = max(len(r) for r in runs_rows)
    for g in range(n_gen):
        for r, rows in enumerate(runs_rows):
            if g < len(rows):
                evals, best, bsf, succ = rows[g]
                lines.append(f"{r},{g + 1},{evals},{best},{best - 0.1},{best - 0.2},{bsf},"
                             f"0.2,{succ}\n")
    text = "".join(lines)
    if cut:
        text = text[:-9]  # a kill in the middle of the last line
    (folder / "metrics.csv").write_text(text)
    return folder


@pytest.fixture
def sweep(tmp_path):
    root = tmp_path / "multirun" / "synthetic"
    # IBP.72 in empty: three runs of two generations, final best_so_far 0.1, 0.2, 0.3
    make_job(root, "empty", "IBP.72", [
        [(4, 0.05, 0.05, 0), (8, 0.1, 0.1, 1)],
        [(4, 0.2, 0.2, 2), (8, 0.15, 0.2, 1)],
        [(4, 0.1, 0.1, 1), (8, 0.3, 0.3, 3)]], max_evals=8)
    # Isomap.24.2 in empty: full successes at 4 and 8 evaluations
    make_job(root, "empty", "Isomap.24.2", [
        [(4, 0.505, 0.505, 5), (8, 0.504, 0.505, 5)],
        [(4, 0.3, 0.3, 3), (8, 0.506, 0.506, 5)]], max_evals=8)
    # a plugin embedding, its last line cut by a kill: still running
    make_job(root, "empty", "pca.24.2", [
        [(4, 0.1, 0.1, 1), (8, 0.2, 0.2, 2)],
        [(4, 0.1, 0.1, 1), (8, 0.2, 0.2, 2)]], max_evals=8, cut=True)
    # a failed job
    failed = root / "empty" / "KernelPCA.24.2" / "seed0"
    failed.mkdir(parents=True)
    (failed / "FAILED").write_text("dim = 99: expected an integer from 1 to sensors = 24\n")
    # the sweep asked for Isomap.12.2 too, which has no folder yet
    (root / "multirun.yaml").write_text(yaml.safe_dump({
        "paper_grid": False, "sensors": 72, "dim": 2, "arena": {"name": "empty"},
        "hydra": {"overrides": {"task": ["embedding=identity,isomap,pca,kpca",
                                         "sensors=24,12", "arena=empty"]},
                  "sweeper": {"params": None}}}))
    return root


def test_mean_ci_hand_worked():
    m, lo, hi = mean_ci([0.1, 0.2, 0.3])
    half = 4.302652729749464 * 0.1 / 3 ** 0.5   # t(0.975, 2) * sd / sqrt(n)
    assert m == pytest.approx(0.2) and lo == pytest.approx(0.2 - half)
    assert hi == pytest.approx(0.2 + half)
    assert mean_ci([0.4]) == (0.4, 0.4, 0.4)


def test_statuses(sweep):
    jobs = {j.method: j for j in find_jobs(sweep)}
    assert jobs["IBP.72"].status == "finished" and jobs["Isomap.24.2"].status == "finished"
    assert jobs["pca.24.2"].status == "running"            # the cut line is not a generation
    assert len(jobs["pca.24.2"].metrics[1]["evaluations"]) == 1
    failed = [j for j in find_jobs(sweep) if j.status == "failed"]
    assert len(failed) == 1 and "dim = 99" in failed[0].note


def _report(*args: str) -> int:
    """``python -m embedrl.report ARGS`` in this process (its exit status); a real process
    runs it in test_report_on_a_real_sweep_with_a_plugin."""
    from embedrl.config import run_cli
    from embedrl.report.__main__ import main
    return run_cli(main, list(args))


def test_report_command(sweep, tmp_path):
    assert _report(str(sweep), "--no-embeddings") == 0
    out = sweep / "report"
    assert (out / "curves_empty.png").stat().st_size > 10_000
    rows = {r["method"]: r for r in csv.DictReader(open(out / "summary.csv"))}
    ibp = rows["IBP.72"]
    assert [ibp[k] for k in ("runs", "evaluations", "final_mean")] == ["3", "8", "0.2000"]
    assert float(ibp["t_low"]) == pytest.approx(0.2 - 0.24841, abs=1e-4)
    # finals 0.1, 0.2, 0.3: the median is the middle one, the IQM (rliable's: a quarter
    # cut from each end of 3 runs cuts none) the mean; the bootstrap stays inside the runs
    assert float(ibp["median"]) == pytest.approx(0.2) and float(ibp["iqm"]) == pytest.approx(0.2)
    assert 0.1 <= float(ibp["boot_low"]) < 0.2 < float(ibp["boot_high"]) <= 0.3
    # best policies: run 0's best (0.1) had 1 goal, run 1's (0.2, gen 1) 2, run 2's 3 -> 6/15
    assert float(ibp["best_goal_share"]) == pytest.approx(6 / 15, abs=1e-4)
    assert [ibp[k] for k in ("runs_full_success", "evals_to_full_success_median")] == ["0/3", ""]
    # no run at 5 of 5: the rate 0 with Wilson's interval 0 to z^2 / (n + z^2), ERT inf
    assert float(ibp["success_rate"]) == 0 and float(ibp["success_low"]) == 0
    assert float(ibp["success_high"]) == pytest.approx(1.96 ** 2 / (3 + 1.96 ** 2), abs=1e-3)
    assert ibp["ert"] == ibp["ert_low"] == ibp["ert_high"] == "inf"
    iso = rows["Isomap.24.2"]
    # first 5/5 at 4 and 8 evaluations: the median 6, the ERT (4 + 8) / 2 successes = 6
    assert [iso[k] for k in ("runs_full_success", "evals_to_full_success_median")] == ["2/2", "6"]
    assert float(iso["ert"]) == pytest.approx(6.0)
    assert 4 <= float(iso["ert_low"]) <= 6 <= float(iso["ert_high"]) <= 8
    assert rows["pca.24.2"]["status"] == "running"
    report = (out / "report.md").read_text()
    assert "## Not finished" in report
    assert "empty KernelPCA.24.2: failed" in report
    assert "empty Isomap.12.2: missing" in report and "empty IBP.12: missing" in report
    assert "pca.24.2: running" in report
    assert "Isomap.24.2" in (out / "summary.md").read_text()
    # the paper's findings over the sets the folder holds: empty's "every method" pools the
    # 3 runs of IBP.72 (0.1, 0.2, 0.3, none at 5 of 5) and the 2 of Isomap.24.2 (0.505, 0.506)
    (contrast,) = csv.DictReader(open(out / "contrasts.csv"))
    assert (contrast["arena"], contrast["finding"]) == ("empty", "every method learns")
    assert [contrast[k] for k in ("left_runs", "right_runs", "left_mean")] == ["5", "", "0.3222"]
    assert contrast["verdict"] == "not shown"              # 2 of 5 runs at 5 of 5
    assert "## The paper's findings as contrasts" in report
    # written again after a job went away: its pictures go too
    (out / "trajectories").mkdir(exist_ok=True)
    for stale in (out / "curves_mars.png", out / "trajectories" / "mars_IBP.3.png"):
        stale.write_bytes(b"png")
    assert _report(str(sweep), "--no-embeddings") == 0
    assert (out / "curves_empty.png").is_file()
    assert not (out / "curves_mars.png").exists()
    assert not (out / "trajectories" / "mars_IBP.3.png").exists()


def test_every_condition_against_a_baseline(sweep, tmp_path):
    from embedrl.config import UserError
    out = tmp_path / "against"
    # --evals: the tables and curves alone (no best policies to simulate); 8 cuts nothing
    assert _report(str(sweep), "--evals", "8", "--out", str(out), "--against", "IBP.72") == 0
    rows = {r["left"]: r for r in csv.DictReader(open(out / "against.csv"))}
    iso = rows["Isomap.24.2"]
    assert iso["right"] == "IBP.72" and iso["expect"] == "above"
    # Isomap's 2 runs (0.505, 0.506) above each of IBP.72's 3 (0.1, 0.2, 0.3): P = 1, and
    # the exact two-sided rank p of 2 against 3 with no ties is 2 / C(5, 2) = 0.2
    assert float(iso["prob_improvement"]) == 1.0
    assert float(iso["p_rank"]) == pytest.approx(0.2)
    assert "## Every condition against IBP.72" in (out / "report.md").read_text()
    from embedrl.report.__main__ import main
    with pytest.raises(UserError, match="--against 'IBP.99': no such condition"):
        main([str(sweep), "--no-embeddings", "--out", str(tmp_path / "none"),
              "--against", "IBP.99"])
    assert not (tmp_path / "none").exists()              # refused before anything is written
    # --against raw: each 24-sonar reduction beside the raw readings of its 24 sonars,
    # IBP.72 beside none (a lead table needs two sonar counts: none)
    make_job(sweep, "empty", "IBP.24", [[(4, 0.2, 0.2, 2), (8, 0.2, 0.2, 2)]], max_evals=8)
    assert _report(str(sweep), "--evals", "8", "--out", str(out), "--against", "raw") == 0
    rows = [(r["left"], r["right"], r["finding"])
            for r in csv.DictReader(open(out / "against.csv"))]
    assert rows == [(m, "IBP.24", "against the raw sonars") for m in ("Isomap.24.2", "pca.24.2")]
    assert not (out / "lead.csv").exists()


def test_each_reduction_against_the_raw_readings_of_its_sonars():
    from embedrl.report.findings import against, contrast_rows
    from embedrl.runs import Job
    cols = {"evaluations": np.array([4, 8]), "best": np.array([0.1, 0.2]),
            "best_so_far": np.array([0.1, 0.2]), "successes": np.array([1, 2])}

    def job(arena, method, family, sensors, dim, finals):
        runs = {r: {**cols, "best_so_far": np.array([0.0, f])} for r, f in enumerate(finals)}
        return Job(Path("x"), arena, method, family, sensors, dim, 8, {}, runs)

    jobs = [job("a", "IBP.120", "IBP", 120, None, [0.1, 0.2, 0.3]),
            job("a", "Isomap.120.2+of360", "Isomap", 120, 2, [0.4, 0.5]),
            job("a", "KernelPCA.360.2", "KernelPCA", 360, 2, [0.5, 0.5]),   # no IBP.360
            job("b", "Isomap.120.2+of360", "Isomap", 120, 2, [0.5, 0.5])]   # none in b
    (c,) = against(jobs, "raw")
    assert (c.arena, c.left[0], c.right[0], c.expect) == ("a", "Isomap.120.2+of360",
                                                          "IBP.120", "above")
    (row,) = contrast_rows(jobs, [c])
    # both of Isomap's runs above all three of IBP's: P = 1, exact rank p 2 / C(5, 2)
    assert row["prob_improvement"] == 1.0 and row["p_rank"] == pytest.approx(0.2)


def test_the_lead_over_the_raw_readings_against_the_sonars():
    from embedrl.report.lead import lead_rows
    from embedrl.runs import Job

    def job(method, family, sensors, dim, finals):
        runs = {r: {"evaluations": np.array([4, 8]), "best": np.array([0.0, f]),
                    "best_so_far": np.array([0.0, f]), "successes": np.array([0, 1])}
                for r, f in enumerate(finals)}
        return Job(Path("x"), "a", method, family, sensors, dim, 8, {}, runs)

    jobs = [job("IBP.6", "IBP", 6, None, [0.4, 0.4, 0.4]),
            job("Isomap.6.2+of360", "Isomap", 6, 2, [0.5, 0.5, 0.5]),
            job("IBP.24", "IBP", 24, None, [0.2, 0.3, 0.4]),
            job("Isomap.24.2+of360", "Isomap", 24, 2, [0.3, 0.5, 0.7]),
            job("IBP.360", "IBP", 360, None, [0.1, 0.1, 0.1]),
            job("Isomap.360.2", "Isomap", 360, 2, [0.5, 0.5, 0.5]),
            job("Isomap.360.2+align", "Isomap", 360, 2, [0.5, 0.5, 0.5])]  # alone: no row
    rows = {r["sensors"]: r for r in lead_rows(jobs)}
    assert sorted(rows) == [6, 24, 360]
    # no spread: the lead and its interval are the one value, 0.5 - 0.4
    assert rows[6]["lead"] == pytest.approx(0.1) and "change" not in rows[6]
    assert rows[6]["lead_low"] == pytest.approx(0.1) == rows[6]["lead_high"]
    # 360 sonars: a lead of 0.4, 0.3 more than at 6, every resample on the same side of 0
    top = rows[360]
    assert top["lead"] == pytest.approx(0.4) and top["change_from"] == 6
    assert top["change"] == pytest.approx(0.3) and top["p_change"] == 0.0
    # 24 sonars: a lead of 0.5 - 0.3 = 0.2 inside its interval, which lies between the
    # smallest and largest differences of resampled means (0.3 - 0.4 and 0.7 - 0.2)
    mid = rows[24]
    assert mid["lead"] == pytest.approx(0.2)
    assert -0.1 <= mid["lead_low"] < 0.2 < mid["lead_high"] <= 0.5
    assert mid["change_low"] < 0.1 < mid["change_high"] and mid["p_change"] > 0.05
    assert mid["p_change_holm"] >= mid["p_change"]


def test_two_folders_are_reported_together(sweep, tmp_path):
    from embedrl.report.__main__ import main
    rl = tmp_path / "rl"
    make_job(rl, "empty", "PPO.IBP.72", [[(6, 0.4, 0.4, 4), (14, 0.5, 0.5, 5)]], max_evals=0)
    main([str(rl), str(sweep), "--no-embeddings", "--out", str(tmp_path / "both")])
    rows = {ln.split(",")[1]: ln.split(",") for ln in
            (tmp_path / "both/summary.csv").read_text().splitlines()[1:]}
    assert {"PPO.IBP.72", "IBP.72", "Isomap.24.2"} <= set(rows)
    assert rows["PPO.IBP.72"][2:5] == ["1", "14", "0.5000"]
    report = (tmp_path / "both/report.md").read_text()
    assert "empty Isomap.12.2: missing" in report        # the sweep's own record still read


def test_report_on_a_real_sweep_with_a_plugin(tmp_path):
    args = ["-m", "arena=one_obstacle", "embedding=pca,identity", "sensors=3", "dim=2",
            "runs=2", "max_evals=8", "es.popsize=4", "sim.max_steps=200", "collect.pool=3000",
            "collect.n_d=300", "hydra.sweep.dir=multirun/real"]
    r = subprocess.run([sys.executable, "-m", "embedrl", *args], capture_output=True,
                       text=True, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([sys.executable, "-m", "embedrl.report", "multirun/real"],
                       capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "multirun/real/report"
    assert (out / "embeddings" / "pca.3.2.png").is_file()
    assert (out / "trajectories" / "one_obstacle_pca.3.2.png").is_file()
    assert (out / "trajectories" / "one_obstacle_IBP.3.png").is_file()
    assert "Not finished" not in (out / "report.md").read_text()


def test_not_a_folder_is_one_line(tmp_path, capsys):
    assert _report(str(tmp_path / "nope")) == 2
    err = capsys.readouterr().err
    assert "is not a folder" in err and "Traceback" not in err and err.count("\n") == 1, err


def test_a_job_of_one_generation_is_drawn(tmp_path):
    # a line needs two points: a job that has one generation so far must still show
    from embedrl.report.curves import arena_figure
    root = tmp_path / "multirun" / "young"
    make_job(root, "empty", "IBP.24", [[(18, 0.3, 0.3, 3)], [(18, 0.5, 0.5, 5)]], max_evals=16)
    make_job(root, "empty", "Isomap.24.2", [[(12, 0.2, 0.2, 2), (24, 0.4, 0.4, 4)]],
             max_evals=16)
    fig = arena_figure("empty", find_jobs(root))
    ibp = fig.axes[0]
    points = [line for line in ibp.lines if line.get_marker() == "o"]
    assert len(points) == 1
    assert list(points[0].get_xdata()) == [18]
    assert points[0].get_ydata()[0] == pytest.approx(0.4)
    reduced = fig.axes[1]
    curves = [line for line in reduced.lines if line.get_label().startswith("Isomap")]
    assert [list(line.get_xdata()) for line in curves] == [[12, 24]]


def test_namesakes_are_told_apart_by_their_folders(tmp_path):
    # a sweep over seed=0,1 gives two IBP.24 jobs: two rows and two curves, not one name twice
    root = tmp_path / "multirun" / "seeds"
    for seed, best in ((0, 0.3), (1, 0.4)):
        folder = make_job(tmp_path / f"made{seed}", "empty", "IBP.24", [[(4, best, best, 3)]],
                          max_evals=4)
        (root / "empty" / "IBP.24").mkdir(parents=True, exist_ok=True)
        folder.rename(root / "empty" / "IBP.24" / f"seed{seed}")
    jobs = find_jobs(root)
    assert sorted(j.label for j in jobs) == ["IBP.24 [seed0]", "IBP.24 [seed1]"]
    from embedrl.report.summary import summary_rows
    rows = summary_rows(jobs)
    assert [(r["method"], r["final_mean"]) for r in rows] == [
        ("IBP.24 [seed0]", pytest.approx(0.3)), ("IBP.24 [seed1]", pytest.approx(0.4))]


def test_allocation_and_online_variants_get_their_own_lines(tmp_path):
    # Alloc.k has no reduction but is not IBP: a panel of its own; the online variants of one
    # condition share a panel and a colour, so their line styles must tell them apart
    from embedrl.report.curves import arena_figure
    root = tmp_path / "multirun" / "future"
    two = [[(12, 0.2, 0.2, 2), (24, 0.4, 0.4, 4)]]
    for method in ("IBP.4", "Alloc.4", "Isomap.72.2", "Isomap.72.2+align", "Isomap.72.2+raw"):
        make_job(root, "one_obstacle", method, two, max_evals=24)
    fig = arena_figure("one_obstacle", find_jobs(root))
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == ["no reduction (IBP)", "evolved sensor directions (Alloc)",
                      "Isomap, 2 dims"]
    def curves(ax):
        return [line for line in ax.lines if not line.get_label().startswith("_")]
    assert [line.get_label() for line in curves(fig.axes[1])] == ["Alloc.4 (1 runs)"]
    styles = {line.get_label().split()[0]: line.get_linestyle() for line in curves(fig.axes[2])}
    assert styles == {"Isomap.72.2": "-", "Isomap.72.2+align": "--", "Isomap.72.2+raw": ":"}
    # a sweep of reductions only (the online experiment) has no empty IBP panel
    fig = arena_figure("one_obstacle", [j for j in find_jobs(root) if j.dim is not None])
    assert [ax.get_title() for ax in fig.axes] == ["Isomap, 2 dims"]


def test_curves_on_four_worlds_a_generation_stay_inside_their_panels():
    # fitness summed over 4 worlds runs to about 2, four times one arena's ceiling
    from embedrl.report.curves import arena_figure
    root = Path(__file__).resolve().parents[1] / "results" / "generalization"
    for arena, worlds in (("generated-o2-s0-k4", 4), ("two_obstacles", 1)):
        jobs = [j for j in find_jobs(root) if j.arena == arena]
        highest = max(c["best_so_far"].max() for j in jobs for c in j.metrics.values())
        assert 0.4 * worlds < highest
        for ax in arena_figure(arena, jobs).axes:
            assert highest < ax.get_ylim()[1] < 0.6 * worlds


def test_a_best_policy_on_four_worlds_a_generation_is_drawn_where_it_earned_its_fitness(
        monkeypatch, tmp_path):
    import torch

    from embedrl.evolution.rebuild import best_genomes, condition_of
    from embedrl.report import folder
    drawn = {}
    monkeypatch.setattr(folder, "best_policy_figure",
                        lambda ev, arena, *a: drawn.update(arena=arena, title=a[-2]))
    monkeypatch.setattr(folder, "save", lambda fig, path: None)
    root = Path(__file__).resolve().parents[1] / "results" / "generalization"
    job = next(j for j in find_jobs(root)
               if (j.arena, j.method) == ("generated-o2-s0-k4", "IBP.6"))
    assert folder._draw_best_policy(job, tmp_path / "x.png")
    generation = int(drawn["title"].split()[-1])
    condition = condition_of(job.path)
    fitness, genomes = best_genomes(job.path)
    run = int(np.argmax(fitness))
    worlds = condition.arenas(generation)
    assert torch.equal(drawn["arena"].rects, worlds[0].rects)
    # that generation's four worlds give the genome its recorded fitness back
    genome = torch.as_tensor(genomes[run:run + 1], dtype=torch.float32)
    total = sum(float(condition.with_arena(w).evaluate(genome).fitness[0]) for w in worlds)
    assert total == pytest.approx(fitness[run], abs=1e-5)


def test_many_reductions_at_one_dimension_wrap_onto_rows(tmp_path):
    # the embeddings comparison: seven families at 2 dims, four panels a row at most
    from embedrl.report.curves import arena_figure
    root = tmp_path / "multirun" / "many"
    two = [[(12, 0.2, 0.2, 2), (24, 0.4, 0.4, 4)]]
    families = ("Isomap", "KernelPCA", "pca", "lle", "laplacian")
    for family in families:
        make_job(root, "two_obstacles", f"{family}.72.2", two, max_evals=24)
    fig = arena_figure("two_obstacles", find_jobs(root), max_columns=3)
    spots = [(ax.get_subplotspec().rowspan.start, ax.get_subplotspec().colspan.start)
             for ax in fig.axes]
    assert [ax.get_title() for ax in fig.axes] == [
        "Isomap, 2 dims", "KernelPCA, 2 dims", "laplacian, 2 dims", "lle, 2 dims",
        "pca, 2 dims"]
    assert spots == [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1)]
    assert fig.get_size_inches()[0] == pytest.approx(3 * 5.2)
    one_row = arena_figure("two_obstacles", find_jobs(root))
    assert {ax.get_subplotspec().rowspan.start for ax in one_row.axes} == {0}


def test_the_jobs_a_sweep_asked_for_are_named_with_their_collection(tmp_path):
    from embedrl.runs import expected_jobs
    (tmp_path / "multirun.yaml").write_text(yaml.safe_dump({
        "paper_grid": False, "sensors": 72, "dim": 2, "arena": {"name": "two_obstacles"},
        "collect": {"sensors": 360, "seed": 0},
        "hydra": {"overrides": {"task": []},
                  "sweeper": {"params": {"embedding": "isomap,identity",
                                         "sensors": "72,360"}}}}))
    assert sorted(m for _, m in expected_jobs(tmp_path)) == [
        "IBP.360", "IBP.72", "Isomap.360.2", "Isomap.72.2+of360"]
    (tmp_path / "multirun.yaml").write_text(yaml.safe_dump({
        "paper_grid": False, "sensors": 72, "dim": 2, "arena": {"name": "two_obstacles"},
        "hydra": {"overrides": {"task": []},
                  "sweeper": {"params": {"embedding": "isomap", "collect.seed": "1,2"}}}}))
    assert sorted(m for _, m in expected_jobs(tmp_path)) == [
        "Isomap.72.2+collect1", "Isomap.72.2+collect2"]
