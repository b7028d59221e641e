"""The render and bench commands, as a user types them (render's, and the sim and evolve
benches', through their entry points in this process: a process would spend most of its
time importing; the scale bench and an empty laps folder run as processes)."""

import csv
import subprocess
import sys

import pytest


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


@pytest.fixture
def bench(command_here):
    """``python -m embedrl.bench ARGS`` in this process (conftest.py's ``command_here``)."""
    from embedrl.bench.__main__ import main
    return lambda *args: command_here(main, args)


def render(*args: str) -> int:
    """``python -m embedrl.render ARGS`` (its exit status)."""
    from embedrl.config import run_cli
    from embedrl.render import main
    return run_cli(main, list(args))


@pytest.mark.parametrize("arena", ["collect", "two_obstacles"])
def test_render_arena_writes_png(tmp_path, arena):
    out = tmp_path / "a.png"
    assert render(f"arena={arena}", f"out={out}") == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000


def test_render_unknown_arena_is_one_line(capsys):
    assert render("arena=mars") == 2
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0 and "Traceback" not in err
    assert "arena/mars" in err and "two_obstacles" in err


def test_bench_sim_prints_table(bench):
    r = bench("sim", "--batches", "16")
    assert r.returncode == 0, r.stderr
    assert "| 16 |" in r.stdout and "cast robots/s" in r.stdout
    if "VMAS" in r.stdout:  # the bench extra: our rays agree with VMAS's Lidar
        err = float(r.stdout.strip().splitlines()[-1].split("|")[-2])
        assert err < 1e-3


def test_bench_evolve_prints_both_loops(bench):
    r = bench("evolve", "--runs", "1", "--generations", "1", "sim.max_steps=150",
              "collect.pool=3000", "collect.n_d=300")
    assert r.returncode == 0, r.stderr
    for text in ("IBP.72", "Isomap.72.2", "KernelPCA.24.5", "fast / reference",
                 "neighbour hit rate", "reference us / step", "the three conditions together"):
        assert text in r.stdout, text


def test_bench_evolve_after_splits_a_late_generation(tmp_path, bench, monkeypatch):
    monkeypatch.setenv("EMBEDRL_CACHE", str(tmp_path))
    r = bench("evolve", "--after", "14", "--runs", "1", "sim.max_steps=150",
              "collect.pool=3000", "collect.n_d=300")
    assert r.returncode == 0, r.stderr
    for text in ("after 14 evaluations", "Isomap.72.2 one_obstacle",
                 "KernelPCA.24.5 two_obstacles", "in time-outs", "of it sonar us",
                 "scan GEMM us", "Python us", "0 of 60", "fast s (laps skip)", "skipped",
                 "outcomes unlike off"):
        assert text in r.stdout, text
    rows = [ln for ln in r.stdout.splitlines() if ln.startswith("| Isomap.72.2")]
    assert rows[0].split("|")[2].strip() == "3"    # 14 evaluations: 2 generations of 12
    assert list(tmp_path.glob("bench/*Isomap.72.2*/fitness.npy"))   # the runs it continued


def test_bench_startup_times_a_job_paused_and_its_peer(bench, monkeypatch):
    # real processes, of a command that prints its config and ends (no job run: three job
    # starts would cost this test 15 s); the job the bench times is the soak's
    from embedrl.bench import startup
    monkeypatch.setattr(startup, "JOB", ["--cfg", "job"])
    r = bench("startup", "--rounds", "1")
    assert r.returncode == 0, r.stderr
    rows = [ln.split("|") for ln in r.stdout.splitlines()
            if ln.startswith(("| paused", "| collector"))]
    assert [row[1].strip() for row in rows] == ["paused (as a job runs)",
                                                "collector as Python's defaults (peer)"]
    for row in rows:                    # CPU and wall seconds of a real process
        assert 0.05 < float(row[2]) < 300 and 0.05 < float(row[4]) < 300, row
    refused = bench("startup", "--rounds", "0")
    assert refused.returncode == 2 and refused.stderr.startswith("error: --rounds = 0: ")


def test_bench_compose_times_both_loaders_in_turn(bench):
    from embedrl import hydra_files
    from embedrl.bench import compose
    r = bench("compose", "--rounds", "1")
    assert r.returncode == 0, r.stderr
    rows = [ln.split("|") for ln in r.stdout.splitlines() if ln.startswith("| every")
            or ln.startswith("| each")]
    assert [row[1].strip() for row in rows] == list(compose.SIDES)
    for row in rows:                           # milliseconds of CPU a compose
        assert 1 < float(row[2]) < 10_000, row
    assert "the peer takes" in r.stdout and hydra_files._ORIGINAL    # installed after it
    refused = bench("compose", "--rounds", "-1")
    assert refused.returncode == 2 and refused.stderr.startswith("error: --rounds = -1: ")


def test_bench_laps_picks_the_generations_after_each_round(tmp_path):
    """The contract's bench: for each job it knows, the generation after 100 and after 250
    evaluations, where the fitness record reaches that far."""
    import numpy as np

    from embedrl.bench.laps import jobs
    for arena, method, gens, popsize in [("one_obstacle", "Isomap.72.2", 21, 12),
                                         ("two_obstacles", "KernelPCA.24.5", 8, 14),
                                         ("two_obstacles", "Other.9.9", 30, 12)]:
        folder = tmp_path / arena / method / "seed0"
        folder.mkdir(parents=True)
        np.save(folder / "fitness.npy", np.zeros((gens, 2, popsize)))
    picked = [(f.parts[-3], f.parts[-2], g) for f, g in jobs(tmp_path, quick=False)]
    assert picked == [("one_obstacle", "Isomap.72.2", 9), ("one_obstacle", "Isomap.72.2", 21),
                      ("two_obstacles", "KernelPCA.24.5", 8)]
    r = subprocess.run([sys.executable, "-m", "embedrl.bench", "laps", str(tmp_path / "none")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "no job of the grid" in r.stderr


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    """A small finished run, as python -m embedrl writes it."""
    from embedrl.app.main import run_experiment
    from embedrl.config import compose
    folder = tmp_path_factory.mktemp("render") / "one_obstacle" / "IBP.6" / "seed0"
    run_experiment(compose(["arena=one_obstacle", "embedding=identity", "sensors=6", "runs=2",
                            "max_evals=16", "sim.max_steps=300", "collect.pool=3000",
                            "collect.n_d=300", "es.popsize=8"]), folder)
    return folder


def test_render_animate_writes_the_best_genomes_episodes_frame_by_frame(run_folder, tmp_path):
    """One frame every `stride` steps of the longest episode and its last, read back by
    imageio; the episode lengths come from the folder's condition evaluated again, here."""
    import imageio.v3 as iio
    import numpy as np
    import torch

    from embedrl.evolution.engine import Engine
    from embedrl.evolution.rebuild import best_genomes, condition_of
    out = tmp_path / "a.gif"
    assert render(str(run_folder), "animate=true", "stride=40", "dpi=30", f"out={out}") == 0
    fitness, genomes = best_genomes(run_folder)
    ev = condition_of(run_folder).evaluate(
        torch.as_tensor(genomes[int(np.argmax(fitness))][None], dtype=torch.float32),
        engine=Engine(kind="reference"))
    longest = int(ev.episodes.steps.max())
    frames = iio.imread(out, index=None)
    assert frames.shape[0] == len(set(range(0, longest + 1, 40)) | {longest})
    assert frames.ndim == 4 and frames.shape[-1] in (3, 4)
    moved = [not np.array_equal(a, b) for a, b in zip(frames[:-1], frames[1:], strict=True)]
    assert all(moved)                        # the robots move from frame to frame


def test_render_folder_without_animate_draws_the_paths(run_folder, tmp_path):
    out = tmp_path / "t.png"
    assert render(str(run_folder), f"out={out}") == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args, message", [
    (["animate=maybe"], "animate = 'maybe': expected true or false"),
    (["animate=true", "fps=0"], "fps = '0': expected an integer >= 1"),
    (["animate=true", "format=avi"], "format = 'avi': expected gif or mp4"),
    (["run=9"], "run = 9: expected 0 to 1"),
    (["speed=2"], "'speed=2': a run folder takes animate="),
])
def test_render_folder_bad_options_are_one_line(run_folder, capsys, args, message):
    assert render(str(run_folder), *args) == 2
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0 and message in err


def test_render_not_a_run_folder_is_one_line(tmp_path, capsys):
    assert render(str(tmp_path), "animate=true") == 2
    assert "not a run folder" in capsys.readouterr().err


def test_render_animate_mp4_is_written_or_names_ffmpeg(run_folder, tmp_path, capsys):
    from matplotlib import animation
    out = tmp_path / "a.mp4"
    status = render(str(run_folder), "animate=true", "format=mp4", "stride=100", "dpi=30",
                    f"out={out}")
    if animation.writers.is_available("ffmpeg"):
        assert status == 0 and out.stat().st_size > 0
    else:                                     # this machine: no ffmpeg
        err = capsys.readouterr().err
        assert status == 2 and err.strip().count("\n") == 0 and "needs ffmpeg" in err
        assert not out.exists()


def test_bench_scale_prints_its_table_and_writes_its_figure(tmp_path, capsys):
    r = run("embedrl.bench", "scale", "--sensors", "12", "--readings", "400",
            "--at-sensors", "12", "--at-readings", "400", "--runs", "1", "--after", "1",
            "--embeddings", "isomap", "--exact-max", "100", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "| axis | embedding | method |" in r.stdout
    rows = list(csv.DictReader(open(tmp_path / "scale.csv")))
    assert [(x["embedding"], x["method"], x["sensors"]) for x in rows] == [
        ("isomap", "landmark", "12"), ("identity", "", "12")]      # no exact fit past 100
    assert all(0.1 < float(x["peak_gb"]) < 6 for x in rows if x["embedding"] == "isomap")
    assert float(rows[0]["generation_after_s"]) > 0 and float(rows[0]["translate_us"]) > 0
    assert (tmp_path / "scale.png").stat().st_size > 10_000
    # in this process: reading a table back measures nothing, and a bad count is one line
    from embedrl.bench.scale import main
    from embedrl.config import run_cli
    capsys.readouterr()
    assert run_cli(main, ["--from", str(tmp_path / "scale.csv"), "--at-sensors", "12",
                          "--at-readings", "400", "--out", str(tmp_path / "again")]) == 0
    assert "scale bench:" not in capsys.readouterr().out
    assert (tmp_path / "again/scale.csv").read_text() == (tmp_path / "scale.csv").read_text()
    assert run_cli(main, ["--sensors", "7"]) == 2
    assert capsys.readouterr().err.strip() == "error: --sensors 7: expected divisors of 360"


def test_scale_exponents_are_the_slopes_of_the_log_log_curves():
    """Hand-made costs: fit time n^2 along the readings, memory 3 n; translation s^0.5
    along the sonars (the crossing, 72 sonars and 3,000 readings, on both curves)."""
    from embedrl.bench.scale import exponents
    rows = [{"axis": "readings", "embedding": "isomap", "method": "exact", "sensors": 72,
             "readings": n, "fit_s": 1e-6 * n ** 2, "peak_gb": 3e-4 * n}
            for n in (1000, 10000, 30000)]
    rows += [{"axis": "sonars", "embedding": "isomap", "method": "exact", "sensors": s,
              "readings": 3000, "fit_s": 9.0, "peak_gb": 0.9, "translate_us": s ** 0.5}
             for s in (6, 72, 360)]
    got = {(e["axis"], e["cost"]): (e["points"], e["exponent"]) for e in exponents(rows)}
    assert got[("readings", "fit_s")][0] == 4
    assert abs(got[("readings", "fit_s")][1] - 2) < 1e-9
    assert abs(got[("readings", "peak_gb")][1] - 1) < 1e-9
    assert abs(got[("sonars", "translate_us")][1] - 0.5) < 1e-9
    assert abs(got[("sonars", "fit_s")][1]) < 1e-9
    assert ("readings", "translate_us") not in got          # one point: no curve
