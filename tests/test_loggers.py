"""logger=csv | tensorboard | mlflow | wandb: each generation's numbers, read back from what
each tracker wrote, equal metrics.csv."""

import csv
import subprocess
import sys

import pytest

from embedrl.config import compose
from embedrl.evolution import evolve

QUICK = ["arena=empty", "embedding=identity", "sensors=6", "runs=2", "max_evals=28",
         "sim.max_steps=300", "collect.pool=3000", "collect.n_d=400"]


def metrics(folder):
    return list(csv.DictReader(open(folder / "metrics.csv")))


def test_tensorboard_scalars_equal_metrics(tmp_path):
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    evolve(compose(QUICK + ["logger=tensorboard"]), tmp_path / "r", show_progress=False)
    # the scalars' file (the hyperparameters go to one of their own, a folder below)
    events = list((tmp_path / "r/logs").glob("*/events.out.tfevents.*"))
    assert len(events) == 1
    acc = EventAccumulator(str(events[0].parent)).Reload()
    for row in metrics(tmp_path / "r"):
        for key in ("best", "mean", "sigma", "successes", "best_so_far"):
            scalars = {e.step: e.value for e in acc.Scalars(f"run{row['run']}/{key}")}
            assert scalars[int(row["evaluations"])] == pytest.approx(float(row[key]), rel=1e-6)
    assert len(acc.Scalars("robot_steps_per_s")) == 2          # one per generation


def test_mlflow_file_store_holds_the_metrics_and_the_config(tmp_path):
    pytest.importorskip("mlflow")
    evolve(compose(QUICK + ["logger=mlflow"]), tmp_path / "r", show_progress=False)
    runs = [p for p in (tmp_path / "r/mlruns").glob("*/*") if (p / "metrics").is_dir()]
    assert len(runs) == 1
    stored = {}
    for path in (runs[0] / "metrics").rglob("*"):
        if path.is_file():
            name = path.relative_to(runs[0] / "metrics").as_posix()
            stored[name] = {int(line.split()[2]): float(line.split()[1])
                            for line in path.read_text().splitlines()}
    for row in metrics(tmp_path / "r"):
        assert stored[f"run{row['run']}/best"][int(row["evaluations"])] == \
            pytest.approx(float(row["best"]), rel=1e-9)
    assert (runs[0] / "params/es.sigma0").read_text().strip() == "0.25"


@pytest.mark.parametrize("kind", ["csv", "wandb"])
def test_csv_and_offline_wandb_write_their_files(tmp_path, kind):
    if kind == "wandb":
        pytest.importorskip("wandb")
    evolve(compose(QUICK + [f"logger={kind}"]), tmp_path / "r", show_progress=False)
    if kind == "csv":
        files = list((tmp_path / "r/logs").rglob("run0/best.csv"))
        assert files and len(files[0].read_text().strip().splitlines()) == 2
    else:
        assert list((tmp_path / "r/wandb").glob("offline-run-*"))


def test_a_run_resumed_with_a_logger_goes_on(tmp_path):
    evolve(compose(QUICK + ["logger=csv"]), tmp_path / "r", show_progress=False)
    longer = [o if not o.startswith("max_evals") else "max_evals=42" for o in QUICK]
    evolve(compose(longer + ["logger=csv"]), tmp_path / "r", show_progress=False)
    evolve(compose(longer), tmp_path / "fresh", show_progress=False)
    fresh = (tmp_path / "fresh/metrics.csv").read_bytes()
    assert (tmp_path / "r/metrics.csv").read_bytes() == fresh


def test_an_unknown_logger_is_one_line(tmp_path):
    r = subprocess.run([sys.executable, "-m", "embedrl", *QUICK, "logger.kind=neptune",
                        f"hydra.run.dir={tmp_path / 'r'}"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "logger.kind = 'neptune': expected one of none, csv, tensorboard" in r.stderr
