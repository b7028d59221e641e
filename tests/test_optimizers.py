"""Every registered optimizer (config group ``es``): the interface, seeds, replay, pickling,
that it maximises, and runs that resume byte for byte.  A new optimizer in
``evolution.optimizers.KINDS`` is tested here for free."""

import pickle

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from embedrl.config import UserError, compose
from embedrl.evolution import evolve
from embedrl.evolution.optimizers import KINDS, make_optimizer, pycma_popsize

N = 12                                   # genes of the small problems below
TARGET = np.linspace(0.1, 0.9, N)        # a hand-made optimum, away from x0 = 0.5


def es_of(kind: str, *overrides: str):
    return compose([f"es={kind}", *overrides]).es


def sphere(genomes: np.ndarray) -> np.ndarray:
    """[runs, popsize] fitness to maximise: minus the squared distance to TARGET."""
    return -((genomes - TARGET) ** 2).sum(axis=-1)


def run_for(opt, state, generations: int, record: list | None = None):
    for _ in range(generations):
        genomes = opt.ask(state)
        fitness = sphere(genomes)
        if record is not None:
            record.append(fitness)
        state = opt.tell(state, genomes, fitness)
    return state


def test_the_group_lists_every_registered_optimizer():
    from pathlib import Path
    options = {p.stem for p in (Path(__file__).parents[1] / "conf/es").glob("*.yaml")}
    assert options == set(KINDS)
    for kind in KINDS:
        assert make_optimizer(es_of(kind)).kind == kind


@pytest.mark.parametrize("kind", KINDS)
def test_ask_gives_every_run_a_population_of_finite_float64(kind):
    opt = make_optimizer(es_of(kind))
    state = opt.start(N, seed=0, runs=3)
    genomes = opt.ask(state)
    popsize = opt.popsize(N)
    assert genomes.shape == (3, popsize, N) and genomes.dtype == np.float64
    assert np.isfinite(genomes).all()
    # pycma's default population (made even for PGPE's pairs): 4 + floor(3 ln 12) = 11
    assert popsize == (12 if kind == "pgpe" else 11) == pycma_popsize(N) + (kind == "pgpe")
    # the first population is spread around x0 = 0.5 by about sigma0 = 0.25
    assert abs(genomes.mean() - 0.5) < 0.1 and 0.1 < genomes.std() < 0.4
    state = opt.tell(state, genomes, sphere(genomes))
    sigma = opt.sigma(state)
    assert sigma.shape == (3,) and np.isfinite(sigma).all() and (sigma > 0).all()


@pytest.mark.parametrize("kind", KINDS)
def test_seeds_and_runs_have_streams_of_their_own(kind):
    opt = make_optimizer(es_of(kind))
    first = {s: opt.ask(opt.start(N, seed=s, runs=3)) for s in (0, 1)}
    assert np.array_equal(first[0], opt.ask(opt.start(N, seed=0, runs=3)))   # same seed
    pairs = [(s, r) for s in (0, 1) for r in range(3)]
    for i, (s, r) in enumerate(pairs):
        for t, q in pairs[i + 1:]:
            assert not np.allclose(first[s][r], first[t][q]), ((s, r), (t, q))
    # run r of a seed does not depend on how many runs there are, generations later too
    a, b = opt.start(N, 1, 2), opt.start(N, 1, 3)
    for _ in range(4):
        ga, gb = opt.ask(a), opt.ask(b)
        assert np.array_equal(ga, gb[:2])
        a, b = opt.tell(a, ga, sphere(ga)), opt.tell(b, gb, sphere(gb))


@pytest.mark.parametrize("kind", KINDS)
def test_replaying_the_fitness_record_rebuilds_the_state(kind):
    opt = make_optimizer(es_of(kind))
    record: list = []
    state = run_for(opt, opt.start(N, 3, 2), 6, record)
    replayed = opt.start(N, 3, 2)
    for fitness in record:                       # ask, tell what was recorded: no objective
        replayed = opt.tell(replayed, opt.ask(replayed), fitness)
    assert np.array_equal(opt.ask(state), opt.ask(replayed))


@pytest.mark.parametrize("kind", KINDS)
def test_a_pickled_state_goes_on_as_the_original_and_leaves_torchs_generator_alone(kind):
    opt = make_optimizer(es_of(kind))
    state = run_for(opt, opt.start(N, 0, 2), 3)
    copy = pickle.loads(pickle.dumps(state))
    torch.manual_seed(123)
    before = torch.get_rng_state()
    a = opt.ask(state)
    assert torch.equal(torch.get_rng_state(), before)
    assert np.array_equal(a, opt.ask(copy))


@pytest.mark.parametrize("kind", KINDS)
def test_each_maximises_the_fitness_it_is_told(kind):
    # 40 generations on the sphere: the population's mean comes far closer to TARGET than x0;
    # an optimizer told the fitness with the wrong sign walks away from it
    opt = make_optimizer(es_of(kind))
    state = run_for(opt, opt.start(N, 0, 2), 40)
    start = ((0.5 - TARGET) ** 2).sum()                                # 0.72
    final = -sphere(opt.ask(state).mean(axis=1, keepdims=True))[:, 0]
    assert (final < 0.25 * start).all(), (kind, final, start)


@pytest.mark.parametrize("override, message", [
    ("es.kind=pso", "es.kind = 'pso': expected one of cma, sep_cma, pgpe, cem, oneplusone"),
    ("es.popsize=3", "es.popsize = 3: expected an even number"),
    ("es.stdev_learning_rate=-1", "es.stdev_learning_rate = -1"),
    ("es.max_speed=0", "es.max_speed = 0"),
])
def test_bad_values_are_one_line(override, message):
    with pytest.raises(UserError) as info:
        make_optimizer(es_of("pgpe", override))
    assert message in str(info.value) and "\n" not in str(info.value)


def test_bad_values_of_the_others_are_one_line():
    for kind, override, message in [("cem", "es.parenthood_ratio=1.5", "parenthood_ratio"),
                                    ("ngopt", "es.budget=0", "es.budget = 0"),
                                    ("sep_cma", "es.sigma0=0", "es.sigma0 = 0")]:
        with pytest.raises(UserError, match=message):
            make_optimizer(es_of(kind, override))


QUICK = ["arena=one_obstacle", "embedding=identity", "sensors=6", "runs=2",
         "sim.max_steps=300", "collect.pool=3000", "collect.n_d=400"]


@pytest.mark.parametrize("kind", KINDS)
def test_a_run_continued_or_replayed_is_the_run_never_stopped(kind, tmp_path, tally):
    def run(folder, evals, *extra):
        cfg = compose([*QUICK, f"es={kind}", f"max_evals={evals}", *extra])
        return evolve(cfg, tmp_path / folder, show_progress=False)

    whole = run("whole", 56)
    run("parts", 28)
    run("parts", 56)                                  # resumed from its checkpoint
    run("replayed", 28)
    (tmp_path / "replayed/checkpoint.pkl").unlink()   # a committed round: fitness.npy only
    run("replayed", 56)
    for folder in ("parts", "replayed"):
        for name in ("metrics.csv", "best_genomes.csv", "fitness.npy"):
            assert (tmp_path / folder / name).read_bytes() == \
                (tmp_path / "whole" / name).read_bytes(), (folder, name)
    other = run("seed1", 28, "seed=1")
    assert not np.array_equal(other.best_genome[0], whole.best_genome[0])
    # legends and folders tell the optimizers apart; the paper's names stay for cma
    method = OmegaConf.load(tmp_path / "whole/config.yaml").method
    assert method == ("IBP.6" if kind == "cma" else f"IBP.6+{kind}")
    tally["optimizers: runs continued from a checkpoint to the same 3 files"] += 1
    tally["optimizers: runs replayed from fitness.npy alone to the same 3 files"] += 1


def test_a_folder_written_before_the_group_had_a_kind_resumes_as_cma(tmp_path):
    cfg = compose([*QUICK, "max_evals=14"])
    evolve(cfg, tmp_path / "old", show_progress=False)
    text = (tmp_path / "old/config.yaml").read_text()
    assert "kind: cma\n" in text
    (tmp_path / "old/config.yaml").write_text(text.replace("  kind: cma\n", "", 1))
    evolve(compose([*QUICK, "max_evals=28"]), tmp_path / "old", show_progress=False)
    evolve(compose([*QUICK, "max_evals=28"]), tmp_path / "new", show_progress=False)
    assert (tmp_path / "old/metrics.csv").read_bytes() == \
        (tmp_path / "new/metrics.csv").read_bytes()


def test_the_optimizer_extras_keep_the_pinned_cma():
    # the committed grid resumes by replaying pycma: the extra must not move it
    from importlib.metadata import requires, version
    from pathlib import Path

    from packaging.requirements import Requirement
    pins = dict(line.split("==") for line in
                (Path(__file__).parents[1] / "constraints.txt").read_text().splitlines()
                if "==" in line and not line.startswith("#"))
    assert version("cma") == pins["cma"]
    for extra in ("evotorch", "nevergrad"):
        assert version(extra) == pins[extra]
        for text in requires(extra) or []:
            req = Requirement(text)
            if req.name == "cma":
                assert req.specifier.contains(pins["cma"]), (extra, text)


KILLED = [*QUICK, "max_evals=84", "sim.max_steps=400"]   # 6 generations of 14 genomes


def test_each_optimizer_killed_mid_run_and_started_again_is_the_run_never_stopped(tmp_path,
                                                                                  tally):
    # SIGKILL once two generations are written, start again, compare with a run never
    # stopped; the five at once, so that their start-ups overlap.  Started again in this
    # process (the command's own evolve on the killed folder: a process each would spend
    # most of its time importing); test_soak.py kills and restarts a sweep of es=cma as
    # processes 20 times.
    import os
    import signal
    import subprocess
    import sys
    import time

    kinds = [k for k in KINDS if k != "cma"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "NUMBA_NUM_THREADS": "1",
           "OMP_NUM_THREADS": "1"}

    def command(kind):
        return [sys.executable, "-m", "embedrl", *KILLED, f"es={kind}",
                f"hydra.run.dir={tmp_path / kind}"]

    def generations(kind):
        path = tmp_path / kind / "metrics.csv"
        return max(len(path.read_text().splitlines()) - 1, 0) // 2 if path.is_file() else 0

    procs = {k: subprocess.Popen(command(k), env=env, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.PIPE, text=True) for k in kinds}
    deadline = time.time() + 300
    pending = set(kinds)
    while pending and time.time() < deadline:
        for k in list(pending):
            if generations(k) >= 2:
                procs[k].kill()
                pending.discard(k)
        time.sleep(0.02)
    for k in kinds:
        _, err = procs[k].communicate(timeout=120)
        assert procs[k].returncode == -signal.SIGKILL, (k, err[-2000:])
        assert generations(k) < 6, f"{k} finished before it was killed"
    for k in kinds:
        cfg = compose([*KILLED, f"es={k}"])
        evolve(cfg, tmp_path / k, show_progress=False)                   # started again
        evolve(cfg, tmp_path / f"{k}-whole", show_progress=False)
        for name in ("metrics.csv", "best_genomes.csv", "fitness.npy"):
            assert (tmp_path / k / name).read_bytes() == \
                (tmp_path / f"{k}-whole" / name).read_bytes(), (k, name)
        tally["optimizers: SIGKILLed runs resumed byte for byte (one each but cma)"] += 1


def test_the_experiment_names_forty_jobs_apart_and_none_is_a_grid_job():
    import itertools
    cfg = compose(["+experiment=optimizers"], keep_hydra=True)
    params = cfg.hydra.sweeper.params
    assert (cfg.runs, cfg.max_evals, cfg.hydra.sweep.dir) == (20, 250, "results/optimizers")
    names = set()
    for arena, condition, es in itertools.product(*(str(params[k]).split(",") for k in
                                                    ("arena", "+condition", "es"))):
        job = compose(["+experiment=optimizers", f"arena={arena}", f"+condition={condition}",
                       f"es={es}"])
        assert job.es.kind == es != "cma"               # cma's jobs are the grid's
        names.add((arena, job.method))
    assert len(names) == 40
    assert ("two_obstacles", "IBP.72+pgpe") in names
    assert ("one_obstacle", "Isomap.72.2+ngopt") in names
