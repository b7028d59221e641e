"""The render and bench commands, as a user types them (render's through its entry point
in this process: a process would spend most of its time importing)."""

import subprocess
import sys

import pytest


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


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


def test_bench_sim_prints_table():
    r = run("embedrl.bench", "sim", "--batches", "16")
    assert r.returncode == 0, r.stderr
    assert "| 16 |" in r.stdout and "cast robots/s" in r.stdout
    if "VMAS" in r.stdout:  # the bench extra: our rays agree with VMAS's Lidar
        err = float(r.stdout.strip().splitlines()[-1].split("|")[-2])
        assert err < 1e-3


def test_bench_evolve_prints_both_loops():
    r = run("embedrl.bench", "evolve", "--runs", "1", "--generations", "1", "sim.max_steps=150",
            "collect.pool=3000", "collect.n_d=300")
    assert r.returncode == 0, r.stderr
    for text in ("IBP.72", "Isomap.72.2", "KernelPCA.24.5", "fast / reference",
                 "neighbour hit rate", "reference us / step", "the three conditions together"):
        assert text in r.stdout, text


def test_bench_evolve_after_splits_a_late_generation(tmp_path):
    import os
    env = {**os.environ, "EMBEDRL_CACHE": str(tmp_path)}
    args = [sys.executable, "-m", "embedrl.bench", "evolve", "--after", "14", "--runs", "1",
            "sim.max_steps=150", "collect.pool=3000", "collect.n_d=300"]
    r = subprocess.run(args, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    for text in ("after 14 evaluations", "Isomap.72.2 one_obstacle",
                 "KernelPCA.24.5 two_obstacles", "in time-outs", "of it sonar us",
                 "scan GEMM us", "Python us", "0 of 60", "fast s (laps skip)", "skipped",
                 "outcomes unlike off"):
        assert text in r.stdout, text
    rows = [ln for ln in r.stdout.splitlines() if ln.startswith("| Isomap.72.2")]
    assert rows[0].split("|")[2].strip() == "3"    # 14 evaluations: 2 generations of 12
    assert list(tmp_path.glob("bench/*Isomap.72.2*/fitness.npy"))   # the runs it continued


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
