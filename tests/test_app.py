"""``python -m embedrl`` as a user types it: help, bad input, sweeps."""

import os
import subprocess
import sys

import pytest

from embedrl.config import compose

TINY = ["arena=one_obstacle", "embedding=identity", "sensors=3", "runs=1", "max_evals=8",
        "sim.max_steps=200", "collect.pool=3000", "collect.n_d=300", "es.popsize=4"]


def run(args, cwd, timeout=600):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.run([sys.executable, "-m", "embedrl", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout, env=env)


@pytest.fixture
def run_here(command_here):
    """``run`` in this process (conftest.py's ``command_here``)."""
    from embedrl.app.main import cli
    return lambda args, cwd: command_here(cli, args, cwd)


def test_help_and_cfg(tmp_path):
    r = run(["--help"], tmp_path)
    assert r.returncode == 0 and "embedrl" in r.stdout and "embedding" in r.stdout
    assert "isomap" in r.stdout and "pca" in r.stdout  # plugins are options too
    r = run(["--cfg", "job", "embedding=kpca", "sensors=24"], tmp_path)
    assert r.returncode == 0 and "_target_: embedrl.embedding.kpca.KernelPCA" in r.stdout
    assert "sensors: 24" in r.stdout


@pytest.mark.parametrize("command, usage", [
    ("embedrl.report", "usage: python -m embedrl.report"),
    ("embedrl.evaluate", "python -m embedrl.evaluate FOLDER faults=dead"),
    ("embedrl.render", "python -m embedrl.render arena=collect"),
    ("embedrl.rl", "== Configuration groups"),
])
def test_every_command_answers_help_with_its_usage(command, usage, tmp_path):
    r = subprocess.run([sys.executable, "-m", command, "--help"], capture_output=True,
                       text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0 and usage in r.stdout, (r.returncode, r.stdout[:300], r.stderr)


@pytest.mark.parametrize("args, message", [
    (["sensors=5"], "sensors = 5: expected a divisor of 72"),
    (["sensors=abc"], "sensors = 'abc': expected a divisor of 72"),
    (["dim=0"], "dim = 0: expected an integer from 1 to sensors = 72"),
    (["sensors=6", "dim=10"], "dim = 10: expected an integer from 1 to sensors = 6"),
    (["embedding=tsne"], "Could not find 'embedding/tsne'; accepted: autoencoder, identity"),
    (["arena=mars"], "Could not find 'arena/mars'; accepted: collect, empty"),
    (["max_evals=0"], "max_evals = 0: expected an integer >= 1"),
    (["runs=0"], "runs = 0: expected an integer >= 1"),
    (["runs=2.5"], "runs = 2.5: expected an integer >= 1"),
    (["device=tpu"], "device = 'tpu'"),
    (["sim.dt=-1"], "sim.dt = -1"),
    (["sensors=24,12"], "needs -m"),
    (["-m", "sensors=24,5"], "sensors = 5: expected a divisor of 72"),
    (["nonsense_key=1"], "nonsense_key"),
    (["sensors=="], "sensors=="),
    (["engine.kind=bogus"], "engine.kind = 'bogus': expected one of auto, fast, reference"),
    (["engine.cached=1"], "engine.cached = 1: expected an integer >= 2"),
    (["engine.kind=fast", "embedding.projection=native"], "engine.kind = fast does not serve"),
    (["policy=allocation", "policy.k=0"], "policy.k = 0: expected an integer from 1 to 72"),
    (["policy=allocation", "policy.k=73"], "policy.k = 73: expected an integer from 1 to 72"),
    (["policy=alloc"], "Could not find 'policy/alloc'; accepted: allocation, ibp"),
    (["online=align", "online.every=0"], "online.every = 0: expected an integer >= 1"),
    (["online=maybe"], "Could not find 'online/maybe'; accepted: align, off, raw"),
    (["online=raw", "embedding=identity"], "online=raw refits an embedding"),
    (["online=align", "online.fresh=5000"], "online.fresh = 5000: expected an integer from 1"),
    (["collect.sensors=360", "sensors=7"],
     "sensors = 7: expected a divisor of 360 = collect.sensors (360, 180, 120, 90, 72, 60"),
    (["collect.sensors=0"], "collect.sensors = 0: expected an integer >= 1"),
])
def test_bad_input_is_one_line(tmp_path, monkeypatch, capsys, args, message, tally):
    # in-process: the command line is checked before Hydra starts (a process each would
    # spend 4 s importing); test_bad_input.py runs generated ones as a user does too
    from embedrl.app.main import cli
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["embedrl"])
    assert cli(list(args)) == 2
    out = capsys.readouterr()
    err = out.err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert err.startswith("error: ") and message in err, err
    assert not (tmp_path / "outputs").exists() and not (tmp_path / "multirun").exists()
    tally["bad input: hand-written cases, each with its expected message (test_app.py)"] += 1


def test_an_experiment_that_sweeps_takes_a_list_without_m(tmp_path, monkeypatch):
    # +experiment=embeddings sets hydra.mode: MULTIRUN, so Hydra sweeps a list without -m;
    # the check must let it through (and still check each listed value)
    from embedrl.app.main import check_command_line
    from embedrl.config import UserError
    monkeypatch.chdir(tmp_path)
    assert check_command_line(["+experiment=embeddings", "embedding=autoencoder",
                               "arena=two_obstacles,one_obstacle"]) == []
    with pytest.raises(UserError, match="arena/mars"):
        check_command_line(["+experiment=embeddings", "arena=two_obstacles,mars"])


def test_unwritable_output_folder(tmp_path, monkeypatch, capsys):
    from embedrl.app.main import cli
    blocker = tmp_path / "file"
    blocker.write_text("a file, not a folder")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["embedrl"])
    assert cli(TINY + [f"hydra.run.dir={blocker}/run"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert "cannot be created" in err and len(err.strip().splitlines()) == 1


def test_damaged_checkpoint_from_the_command_line(tmp_path, run_here):
    out = tmp_path / "run"
    assert run_here(TINY + [f"hydra.run.dir={out}"], tmp_path).returncode == 0
    metrics = (out / "metrics.csv").read_bytes()
    (out / "checkpoint.pkl").write_bytes(b"garbage")
    (out / "done.json").unlink()     # the whole look (without its note: test_imports.py)
    r = run_here(TINY + [f"hydra.run.dir={out}"], tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "checkpoint" in r.stderr and "damaged" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert (out / "metrics.csv").read_bytes() == metrics


def test_paper_experiment_composes_the_grid():
    cfg = compose(["+experiment=paper"], keep_hydra=True)
    params = cfg.hydra.sweeper.params
    assert params.arena == "empty,one_obstacle,two_obstacles"
    assert cfg.runs == 20 and cfg.paper_grid
    from embedrl.names import in_paper_grid
    jobs = [(e, s, d) for e in ("identity", "isomap", "kpca") for s in (72, 24, 12, 6, 4, 3)
            for d in (10, 5, 2) if in_paper_grid(e, s, d)]
    assert len(jobs) == 6 + 11 + 11
    assert ("isomap", 6, 10) not in jobs and ("kpca", 4, 2) not in jobs


def test_basic_sweep_two_jobs(tmp_path, run_here):
    r = run_here(["-m", *TINY, "sensors=3,4", "hydra.sweep.dir=multirun/t"], tmp_path)
    assert r.returncode == 0, r.stderr
    for method in ("IBP.3", "IBP.4"):
        assert (tmp_path / f"multirun/t/one_obstacle/{method}/seed0/metrics.csv").is_file()
    # a job that failed once (its FAILED marker) and then got through is not failed any more
    stale = tmp_path / "multirun/t/one_obstacle/IBP.3/seed0/FAILED"
    stale.write_text("output folder ... holds a run of another config\n")
    r = run_here(["-m", *TINY, "sensors=3,4", "hydra.sweep.dir=multirun/t"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert not stale.exists()


def test_sweep_product_with_non_conditions_and_identity_over_dims(tmp_path, run_here):
    """sensors=3,6 x dim=2,5 holds 3 -> 5 (no condition: skipped), and identity ignores dim:
    its dim=2 and dim=5 jobs share one folder, the second finds the run done."""
    r = run_here(["-m", *[a for a in TINY if not a.startswith("embedding")],
             "embedding=identity,pca", "sensors=3,6", "dim=2,5",
             "hydra.sweep.dir=multirun/p"], tmp_path)
    assert r.returncode == 0, r.stderr
    root = tmp_path / "multirun/p/one_obstacle"
    ran = sorted(p.parent.parent.name for p in root.rglob("metrics.csv"))
    assert ran == ["IBP.3", "IBP.6", "pca.3.2", "pca.6.2", "pca.6.5"]
    assert "dim 5 > sensors 3 is not a condition" in r.stderr + r.stdout
    assert not (root / "pca.3.5").exists()  # a skipped job leaves no folder behind
    assert not list(root.rglob("FAILED"))
    rows = (root / "IBP.3/seed0/metrics.csv").read_text().splitlines()
    assert len(rows) == 1 + 2  # one run, two generations: computed once, not twice


def test_a_sweep_whose_jobs_would_share_a_folder_is_refused_then_named_apart(tmp_path,
                                                                             run_here, capfd):
    # es.sigma0 is not in the folder name: both jobs would land in .../IBP.3/seed0 and the
    # second be refused mid-sweep, so the sweep is refused before it starts, with the fix
    r = run_here(["-m", *TINY, "es.sigma0=0.2,0.3", "hydra.sweep.dir=multirun/s"], tmp_path)
    assert r.returncode == 2
    err = r.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "es.sigma0=0.2 and es.sigma0=0.3 would write to the same folder" in err
    assert not (tmp_path / "multirun/s").exists()
    subdir = err.split("hydra.sweep.subdir=")[1].strip("'")
    r = run_here(["-m", *TINY, "es.sigma0=0.2,0.3", "hydra.sweep.dir=multirun/s",
             f"hydra.sweep.subdir={subdir}"], tmp_path)
    assert r.returncode == 0, r.stderr
    root = tmp_path / "multirun/s/one_obstacle/IBP.3"
    assert sorted(p.parent.parent.name for p in root.rglob("metrics.csv")) == [
        "es.sigma0_0.2", "es.sigma0_0.3"]
    from embedrl.config import run_cli
    from embedrl.report.__main__ import main as report
    assert run_cli(report, ["multirun/s", "--no-embeddings"]) == 0
    printed = capfd.readouterr().out
    assert "IBP.3 [es.sigma0_0.2/seed0]" in printed
    assert "IBP.3 [es.sigma0_0.3/seed0]" in printed


def test_sweeps_whose_jobs_share_a_folder_as_one_run_pass_the_check(tmp_path):
    # identity ignores dim, and a larger max_evals continues a run: no refusal
    from embedrl.app.main import check_command_line
    check_command_line(["-m", *TINY, "dim=2,3", "max_evals=8,12",
                        f"hydra.sweep.dir={tmp_path / 'm'}"])


def test_the_check_skips_what_the_sweep_skips(tmp_path):
    # pca with 3 sensors to 5 dims is no condition: the sweep skips it, so must the check
    from embedrl.app.main import check_command_line
    check_command_line(["-m", *[a for a in TINY if not a.startswith("embedding")],
                        "embedding=pca", "sensors=3,6", "dim=2,5",
                        f"hydra.sweep.dir={tmp_path / 'm'}"])


def test_a_reduction_fitted_to_another_collection_is_named_apart():
    assert compose(["+condition=isomap72_2", "collect.seed=3"]).method == "Isomap.72.2+collect3"
    assert compose(["+condition=isomap72_2"]).method == "Isomap.72.2"      # the grid's name
    assert compose(["embedding=identity", "collect.seed=3"]).method == "IBP.72"  # no readings
    cfg = compose(["+experiment=collections"], keep_hydra=True)
    assert cfg.arena.name == "two_obstacles" and cfg.max_evals == 250
    assert cfg.hydra.sweeper.params["collect.seed"] == "1,2,3,4"


def test_a_reduction_of_another_collection_robot_is_named_apart():
    """+of<count> where the readings come from a collection robot of another count; the
    72-sonar default keeps every name (and cache key) it had."""
    assert compose(["collect.sensors=360", "sensors=72"]).method == "Isomap.72.2+of360"
    assert compose(["collect.sensors=360", "sensors=120"]).method == "Isomap.120.2+of360"
    assert compose(["collect.sensors=360", "sensors=360"]).method == "Isomap.360.2"
    assert compose(["collect.sensors=360", "embedding=identity", "sensors=72"]).method \
        == "IBP.72"                                   # the raw readings use no collection
    assert compose(["collect.sensors=72", "+condition=kpca72_2"]).method == "KernelPCA.72.2"


def test_the_redundancy_experiment_has_its_9_jobs():
    cfg = compose(["+experiment=redundancy"], keep_hydra=True)
    params = cfg.hydra.sweeper.params
    assert cfg.max_evals == 250 and cfg.runs == 20 and cfg.arena.name == "two_obstacles"
    names = set()
    for e in params.embedding.split(","):
        for s in params.sensors.split(","):
            job = compose(["+experiment=redundancy", f"embedding={e}", f"sensors={s}"])
            assert job.collect.sensors == 360 and job.dim == 2
            names.add(job.method)
    assert names == {"Isomap.72.2+of360", "Isomap.120.2+of360", "Isomap.360.2",
                     "KernelPCA.72.2+of360", "KernelPCA.120.2+of360", "KernelPCA.360.2",
                     "IBP.72", "IBP.120", "IBP.360"}


def test_the_generalization_experiment_has_its_13_jobs():
    from embedrl.app.main import _skip_reason
    cfg = compose(["+experiment=generalization"], keep_hydra=True)
    params = cfg.hydra.sweeper.params
    run, jobs = [], []
    for a in params.arena.split(","):
        for c in params["+condition"].split(","):
            job = compose([f"arena={a}", f"+condition={c}"])   # ${method} reads this choice
            jobs.append(job)
            if _skip_reason(job, job.method, True) is None:
                run.append((job.arena.name, job.method))
    assert len(run) == 13 and len(set(run)) == 13
    assert ("generated-o2-s0-k4", "Isomap.72.2+align") in run
    assert ("two_obstacles", "Isomap.72.2+align") not in run
    assert all(j.arena.get("per_generation") == 4 for j in jobs
               if j.arena.name.startswith("generated"))


def test_help_lists_the_groups_as_hydra_would(tmp_path, monkeypatch):
    # --help is written without Hydra (app/help.py): its groups must be Hydra's own listing,
    # with a plugin folder in which Python has written its __pycache__ (no group: Hydra's
    # listing leaves it out)
    plugin = tmp_path / "mine"
    (plugin / "embedding").mkdir(parents=True)
    (plugin / "__pycache__").mkdir()
    (plugin / "embedding" / "mine.yaml").write_text("_target_: embedrl.embedding.pca.PCA\n")
    monkeypatch.setenv("EMBEDRL_PLUGIN_PATH", str(plugin))
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from embedrl.app.help import config_groups
    from embedrl.paths import conf_dir
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        loader = GlobalHydra.instance().config_loader()
        groups = sorted(g for g in loader.list_groups("") if g != "hydra")
        hydra_listing = "".join(f"{g}: {', '.join(sorted(loader.get_group_options(g)))}\n"
                                for g in groups)
    assert config_groups() == hydra_listing
    assert "embedding: " in hydra_listing and "lle" in hydra_listing   # the plugins' too
    assert "mine" in hydra_listing and "__pycache__" not in hydra_listing
