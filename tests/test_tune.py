"""Hyperparameter search through Hydra's Optuna sweeper: the run's objective, trial folders,
interval sweeps through the pre-sweep check, and a study that survives SIGKILL."""

import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest
import yaml

from embedrl.app.main import check_command_line
from embedrl.app.objective import objective
from embedrl.config import UserError

pytest.importorskip("hydra_plugins.hydra_optuna_sweeper")

SMALL = ["runs=1", "arena=empty", "embedding=identity", "sensors=6", "sim.max_steps=300",
         "collect.pool=3000", "collect.n_d=400"]


@pytest.fixture
def sweep_here(command_here):
    """``python -m embedrl -m ARGS`` into ``folder``, in this process (conftest.py's
    ``command_here``; the killed study below is a process)."""
    from embedrl.app.main import cli
    return lambda folder, *args: command_here(
        cli, ["-m", *args, *SMALL, f"hydra.sweep.dir={folder}"], folder)


def trial_folders(tmp_path):
    return sorted((tmp_path / "empty/IBP.6").glob("trial*"))


def test_objective_of_a_hand_written_metrics_file(tmp_path):
    metrics = tmp_path / "metrics.csv"
    metrics.write_text(
        "run,generation,evaluations,best,mean,worst,best_so_far,sigma,successes\n"
        "0,1,4,0.3,0.1,0.0,0.3,0.25,3\n1,1,4,0.1,0.0,-0.1,0.1,0.25,1\n2,1,4,0.2,0.1,0.0,0.2,0.25,2\n"
        "0,2,8,0.2,0.1,0.0,0.3,0.2,2\n1,2,8,0.5,0.2,0.0,0.5,0.2,5\n2,2,8,0.05,0.0,0.0,0.2,0.2,0\n")
    assert objective("mean_best", metrics) == pytest.approx((0.3 + 0.5 + 0.2) / 3)
    assert objective("median_best", metrics) == pytest.approx(0.3)
    assert objective("mean_last_best", metrics) == pytest.approx((0.2 + 0.5 + 0.05) / 3)
    with pytest.raises(ValueError, match="objective = 'best': expected one of mean_best"):
        objective("best", metrics)


def test_interval_sweeps_pass_the_check_and_get_a_folder_per_trial():
    added = check_command_line(["-m", "hydra/sweeper=optuna", "es.sigma0=interval(0.1,0.4)",
                                "es.popsize=tag(log, int(interval(4, 32)))", *SMALL])
    assert len(added) == 1 and added[0].startswith("hydra.sweep.subdir=")
    assert "trial${hydra:job.num}" in added[0]
    # the user's own subdir is kept; a plain sweep gets nothing added
    assert check_command_line(["-m", "hydra/sweeper=optuna", "es.sigma0=interval(0.1,0.4)",
                               "hydra.sweep.subdir=x${es.sigma0}", *SMALL]) == []
    assert check_command_line(["-m", "seed=0,1", *SMALL]) == []
    # the interval's ends are checked like any value
    with pytest.raises(UserError, match="es.sigma0 = -0.1: expected a finite number > 0"):
        check_command_line(["-m", "hydra/sweeper=optuna", "es.sigma0=interval(-0.1,0.4)",
                            *SMALL])


def test_an_unknown_objective_is_one_line(tmp_path, monkeypatch, capsys):
    from embedrl.app.main import cli
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["embedrl"])
    assert cli(["objective=best", *SMALL]) == 2
    assert capsys.readouterr().err.strip() == "error: objective = 'best': expected one of " \
                                              "mean_best, median_best, mean_last_best"


@pytest.mark.slow
@pytest.mark.parametrize("space", ["es.sigma0=interval(0.1,0.4)", "es.sigma0=choice(0.1,0.25,0.4)"])
def test_the_optuna_sweeper_completes_every_trial(tmp_path, space, sweep_here):
    r = sweep_here(tmp_path, "hydra/sweeper=optuna", "hydra.sweeper.n_trials=3",
              "hydra.sweeper.direction=maximize", space, "max_evals=6")
    assert r.returncode == 0, r.stderr[-2000:]
    result = yaml.safe_load((tmp_path / "optimization_results.yaml").read_text())
    assert isinstance(result["best_value"], float) and "es.sigma0" in result["best_params"]
    folders = trial_folders(tmp_path)
    assert len(folders) == 3 and all((f / "metrics.csv").is_file() for f in folders)
    sigmas = [yaml.safe_load((f / "config.yaml").read_text())["es"]["sigma0"] for f in folders]
    assert all(0.1 <= s <= 0.4 for s in sigmas)
    assert max(objective("mean_best", f / "metrics.csv") for f in folders) == \
        pytest.approx(result["best_value"])


def _states(db):
    try:
        with sqlite3.connect(db) as con:
            return [s for (s,) in con.execute("select state from trials order by number")]
    except sqlite3.OperationalError:          # the sweeper is still creating its tables
        return []


def _last_has_params(db):
    """The last trial's values are drawn (its params written): Optuna marks a trial RUNNING
    before the sampler writes them, and a kill between the two leaves nothing to run again."""
    try:
        with sqlite3.connect(db) as con:
            return con.execute("select count(*) from trial_params p join trials t on "
                               "t.trial_id = p.trial_id where t.number = (select max(number) "
                               "from trials)").fetchone()[0] > 0
    except sqlite3.OperationalError:
        return False


@pytest.mark.slow
def test_a_study_killed_mid_trial_keeps_its_finished_trials(tmp_path, tally, sweep_here):
    args = ["hydra/sweeper=optuna_resumable", "hydra.sweeper.n_trials=3",
            "hydra.sweeper.sampler.seed=1", "es.sigma0=interval(0.1,0.4)", "max_evals=28"]
    cmd = [sys.executable, "-m", "embedrl", "-m", *args, *SMALL, f"hydra.sweep.dir={tmp_path}"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    db = tmp_path / "optuna.db"
    deadline = time.time() + 300
    while time.time() < deadline:         # one trial finished, the next one running
        states = _states(db) if db.is_file() else []
        if states.count("COMPLETE") >= 1 and states[-1] == "RUNNING" and _last_has_params(db):
            break
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    with sqlite3.connect(db) as con:
        before = con.execute("select t.number, v.value from trials t join trial_values v "
                             "on t.trial_id = v.trial_id where t.state = 'COMPLETE'").fetchall()
    assert before and _states(db)[-1] == "RUNNING"
    again = sweep_here(tmp_path, *args)                 # started again in this process
    assert again.returncode == 0, again.stderr[-2000:]
    states = _states(db)
    assert states.count("COMPLETE") == 3 and states.count("RUNNING") == 0
    assert states.count("FAIL") == 1                     # the interrupted one, run again
    with sqlite3.connect(db) as con:
        after = dict(con.execute("select t.number, v.value from trials t join trial_values v "
                                 "on t.trial_id = v.trial_id where t.state = 'COMPLETE'"))
        params = con.execute("select t.number, t.state, p.param_value from trials t join "
                             "trial_params p on t.trial_id = p.trial_id").fetchall()
    assert all(after[n] == v for n, v in before)          # finished trials kept as they were
    interrupted = [v for n, s, v in params if s == "FAIL"]
    assert interrupted[0] in [v for n, s, v in params if s == "COMPLETE"]   # run again
    # 3 trials, and the interrupted run's folder if Hydra had made it before the kill
    assert 3 <= len(trial_folders(tmp_path)) <= 4
    tally["tune: Optuna studies killed mid-trial that kept their finished trials"] += 1


def test_the_study_report_draws_optunas_figures(tmp_path):
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(study_name="s", storage=f"sqlite:///{tmp_path}/optuna.db",
                                direction="maximize", sampler=optuna.samplers.RandomSampler(0))
    study.optimize(lambda t: -(t.suggest_float("es.sigma0", 0.1, 0.4) - 0.25) ** 2
                   + t.suggest_int("es.popsize", 6, 20) * 1e-3, n_trials=8)
    # the command's entry point, in this process
    from embedrl.config import run_cli
    from embedrl.report.study import main
    assert run_cli(main, [str(tmp_path), "--out", str(tmp_path / "out")]) == 0
    for name in ("optimization_history.png", "param_importances.png", "slice.png"):
        assert (tmp_path / "out" / name).stat().st_size > 10_000, name
    table = (tmp_path / "out/trials.md").read_text().splitlines()
    assert len(table) == 2 + 8 and f"{study.best_value:.4f}" in table[2]
