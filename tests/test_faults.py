"""Sonar faults: the rules against an independent reference, the same draws on both loops
and any batch layout, and the one-line errors."""

import math
import sys

import numba
import numpy as np
import pytest
import torch

from embedrl.config import compose
from embedrl.evolution.engine import Engine
from embedrl.evolution.evaluate import evaluate, fault_keys
from embedrl.evolution.loop import first_population
from embedrl.evolution.spec import RunSpec
from embedrl.policy import IBP
from embedrl.sim import Arena, Physics
from embedrl.sim import fault_draws as F
from embedrl.sim.faults import Faults

SMALL = ["collect.pool=3000", "collect.n_d=400"]
RANGE = 1.5


# -- an independent reference of the rules: plain Python ints and floats ------------------------
def ref_fmix(h):
    h ^= h >> 16
    h = (h * 0x85EBCA6B) % 2**32
    h ^= h >> 13
    h = (h * 0xC2B2AE35) % 2**32
    return h ^ (h >> 16)


def ref_mix(h, v):
    return ref_fmix(((h ^ ((v * 0x9E3779B1) % 2**32)) + 0x7F4A7C15) % 2**32)


def ref_uniform(key, salt, index, sensor):
    return (ref_mix(ref_mix(ref_mix(key, salt), index), sensor) >> 8) / 2**24


def ref_key(seed, run, generation, genome, start):
    h = 0x2545F491
    for v in (seed, run, generation, genome, start):
        h = ref_mix(h, v)
    return h


def ref_reading(kind, p, k, sigma, key, index, sensor, n, reading):
    """SPEC's rule for one reading (metres) of sensor ``sensor`` of n."""
    u = [ref_uniform(key, F.CHOOSE, 0, s) for s in range(n)]
    if k is None:
        chosen = u[sensor] < p
    else:
        chosen = sensor in sorted(range(n), key=lambda s: (u[s], s))[:k]
    if kind == "dead":
        return RANGE if chosen else reading
    if kind == "stuck":
        return np.float32(ref_uniform(key, F.STUCK, 0, sensor) * RANGE) if chosen else reading
    if kind == "dropout":
        return RANGE if ref_uniform(key, F.DROP, index, sensor) < p else reading
    r = ref_uniform(key, F.NOISE_R, index, sensor) + 2**-24
    a = ref_uniform(key, F.NOISE_A, index, sensor)
    z = math.sqrt(-2 * math.log(r)) * math.cos(2 * math.pi * a)
    return min(max(np.float32(reading) + np.float32(sigma * z), np.float32(0)), np.float32(RANGE))


def test_the_hash_is_the_reference_on_torch_and_in_numba():
    rng = np.random.default_rng(0)
    idx = rng.integers(0, 2**20, size=(200, 5))
    keys = F.episode_key(*[torch.from_numpy(idx[:, i]) for i in range(5)])
    compiled = numba.njit(lambda a, b, c, d, e: F.episode_key(a, b, c, d, e))
    for row, key in zip(idx, keys.tolist(), strict=True):
        assert key == ref_key(*row.tolist()) == compiled(*row.tolist())
    u = F.uniform(keys[:, None], F.NOISE_A, 77, torch.arange(9)).double()
    u_nb = numba.njit(lambda k, s: F.uniform(k, F.NOISE_A, 77, s))
    for b in range(0, 200, 17):
        for s in range(9):
            assert float(u[b, s]) == ref_uniform(int(keys[b]), F.NOISE_A, 77, s) \
                == u_nb(int(keys[b]), s)


@pytest.mark.parametrize("faults", [Faults("dead", p=0.3), Faults("dead", k=4),
                                    Faults("stuck", p=0.3), Faults("stuck", k=2),
                                    Faults("noise", sigma=0.2), Faults("dropout", p=0.25)])
def test_faulty_readings_follow_the_rules(faults):
    n, B = 12, 40
    keys = F.episode_key(3, torch.arange(B) % 4, 9, torch.arange(B) // 4, 2)
    readings = torch.rand(B, n, generator=torch.Generator().manual_seed(1)) * RANGE
    readings[:, ::5] = RANGE                      # some sonars see nothing
    for index in (0, 7):
        out = F.apply_faults(faults, readings, keys, index, RANGE)
        for b in range(0, B, 7):
            for s in range(n):
                want = ref_reading(faults.kind, faults.p, faults.k, faults.sigma, int(keys[b]),
                                   index, s, n, float(readings[b, s]))
                assert float(out[b, s]) == pytest.approx(float(want), abs=2e-7), (b, s)
        if faults.k is not None:                  # exactly k sonars, the same every step
            assert ((out != readings).sum(dim=1) <= faults.k).all()
            assert (F.chosen(faults, keys, n).sum(dim=1) == faults.k).all()


def test_fault_rates_and_persistence():
    n, B = 24, 4000
    keys = F.episode_key(0, 0, 1, torch.arange(B), 0)
    readings = torch.full((B, n), 0.75)
    dead = Faults("dead", p=0.1)
    a, b = (F.apply_faults(dead, readings, keys, i, RANGE) for i in (0, 500))
    assert torch.equal(a, b)                      # dead for the whole episode
    assert abs(float((a == RANGE).float().mean()) - 0.1) < 0.01
    drop = Faults("dropout", p=0.1)
    a, b = (F.apply_faults(drop, readings, keys, i, RANGE) for i in (0, 1))
    assert abs(float((a == RANGE).float().mean()) - 0.1) < 0.01
    assert not torch.equal(a, b)                  # drawn again every step
    noisy = F.apply_faults(Faults("noise", sigma=0.05), readings, keys, 3, RANGE) - 0.75
    assert abs(float(noisy.mean())) < 0.002 and abs(float(noisy.std()) - 0.05) < 0.002
    stuck = F.apply_faults(Faults("stuck", p=1.0), readings, keys, 3, RANGE)
    assert abs(float(stuck.mean()) - 0.75) < 0.01 and float(stuck.min()) >= 0


def _setup(arena, embedding, sensors, runs=3):
    cfg = compose([f"arena={arena}", f"embedding={embedding}", f"sensors={sensors}", "dim=2",
                   f"runs={runs}", *SMALL])
    emb, _ = RunSpec.from_config(cfg).fitted_embedding()
    policy = IBP(5, emb.dim)
    _, genomes = first_population(cfg.es, policy.n_params, cfg.seed, runs)
    return Arena.from_config(cfg.arena), emb, policy, genomes, genomes.shape[0] // runs


@pytest.mark.parametrize("faults", [Faults("dead", p=0.15), Faults("stuck", k=2),
                                    Faults("noise", sigma=0.05), Faults("dropout", p=0.1)])
@pytest.mark.parametrize("embedding, sensors", [("isomap", 24), ("identity", 6)])
def test_both_loops_give_the_same_episodes_under_faults(faults, embedding, sensors):
    # one run of a population, 500 steps: the reference loop is slow, and 60 episodes that
    # bump, time out and reach the goal under each kind are enough to catch a differing rule
    arena, emb, policy, genomes, popsize = _setup("two_obstacles", embedding, sensors, runs=1)
    physics = Physics(max_steps=500)
    keys = fault_keys(0, 1, 3, popsize, 5)
    ref = evaluate(genomes, arena=arena, sensors=sensors, embedding=emb, policy=policy,
                   physics=physics, faults=faults, fault_keys=keys,
                   engine=Engine(kind="reference")).episodes
    fast = evaluate(genomes, arena=arena, sensors=sensors, embedding=emb, policy=policy,
                    physics=physics, faults=faults, fault_keys=keys,
                    engine=Engine(kind="fast")).episodes
    differ = (ref.steps != fast.steps) | (ref.reached != fast.reached) | \
        (ref.bumped != fast.bumped)
    assert int(differ.sum()) <= 2, int(differ.sum())
    clean = evaluate(genomes, arena=arena, sensors=sensors, embedding=emb, policy=policy,
                     physics=physics, engine=Engine(kind="fast")).episodes
    assert not torch.equal(clean.steps, fast.steps)      # the faults changed something


def test_faults_depend_on_the_episode_not_on_the_batch():
    arena, emb, policy, genomes, popsize = _setup("one_obstacle", "isomap", 24, runs=2)
    physics, faults = Physics(max_steps=400), Faults("dropout", p=0.2)
    keys = fault_keys(0, 4, 3, popsize, 5)
    whole = evaluate(genomes, arena=arena, sensors=24, embedding=emb, policy=policy,
                     physics=physics, faults=faults, fault_keys=keys)
    order = torch.randperm(genomes.shape[0], generator=torch.Generator().manual_seed(0))
    robots = (order[:, None] * 5 + torch.arange(5)).reshape(-1)
    part = evaluate(genomes[order], arena=arena, sensors=24, embedding=emb, policy=policy,
                    physics=physics, faults=faults, fault_keys=keys[robots],
                    engine=Engine(kind="reference"))
    assert torch.equal(part.episodes.steps, whole.episodes.steps[robots]) or \
        int((part.episodes.steps != whole.episodes.steps[robots]).sum()) <= 2


def test_evolving_under_noise_repeats_and_is_named(tmp_path):
    from embedrl.evolution import evolve
    run = ["arena=one_obstacle", "embedding=identity", "sensors=6", "runs=2", "max_evals=28",
           "sim.max_steps=500", "faults=noise", "faults.sigma=0.05", *SMALL]
    a = evolve(compose(run), tmp_path / "a", show_progress=False)
    b = evolve(compose(run), tmp_path / "b", show_progress=False)
    assert (tmp_path / "a/metrics.csv").read_bytes() == (tmp_path / "b/metrics.csv").read_bytes()
    clean = evolve(compose([o for o in run if not o.startswith("faults")]), tmp_path / "c",
                   show_progress=False)
    assert a.best_so_far != clean.best_so_far and b.best_so_far == a.best_so_far
    assert compose(run).method == "IBP.6+noise0.05"


@pytest.mark.parametrize("override, message", [
    ("faults.p=1.5", "faults.p = 1.5: expected a probability in [0, 1]"),
    ("faults.k=-1", "faults.k = -1: expected null (use faults.p) or an integer >= 0"),
    ("faults.k=7", "faults.k = 7: more than the 6 sonars"),
    ("faults.sigma=-0.1", "faults.sigma = -0.1: expected a finite number >= 0 (metres)"),
    ("faults.kind=melted", "faults.kind = 'melted': expected one of none, dead, stuck"),
])
def test_bad_fault_values_are_one_line(tmp_path, monkeypatch, capsys, override, message):
    # in-process, through the command's own entry point (test_bad_input.py runs such
    # commands as processes too: a process each would spend 4 s importing)
    from embedrl.app.main import cli
    monkeypatch.setattr(sys, "argv", ["embedrl"])
    assert cli(["faults=dead", override, "embedding=identity", "sensors=6",
                f"hydra.run.dir={tmp_path / 'r'}"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.strip().count("\n") == 0 and message in err, err
    assert not (tmp_path / "r").exists()


def _evaluate(*args) -> int:
    """``python -m embedrl.evaluate ARGS``, in this process (its exit status)."""
    from embedrl.config import run_cli
    from embedrl.evaluate.__main__ import main
    return run_cli(main, [str(a) for a in args])


def test_evaluate_under_faults_and_none_gives_the_recorded_best(tmp_path):
    import csv

    from embedrl.evolution import evolve
    run = ["arena=one_obstacle", "embedding=isomap", "sensors=24", "runs=3", "max_evals=24",
           "sim.max_steps=600", *SMALL]
    evolve(compose(run), tmp_path / "sweep/one_obstacle/Isomap.24.2/seed0", show_progress=False)
    folder = tmp_path / "sweep"
    assert _evaluate(folder, "faults=none") == 0
    recorded = [float(line.split(",")[1]) for line in
                (folder / "one_obstacle/Isomap.24.2/seed0/best_genomes.csv").read_text()
                .splitlines()[1:]]
    rows = list(csv.DictReader(open(folder / "robustness.csv")))
    assert [float(r["fitness"]) for r in rows] == recorded          # exactly, run by run
    assert _evaluate(folder, "faults=dead", "faults.p=0,0.3,1", "draws=4") == 0
    rows = list(csv.DictReader(open(folder / "robustness.csv")))
    dead = [r for r in rows if r["kind"] == "dead"]
    assert len(dead) == 9                  # level 0 draws nothing, so it is evaluated once
    assert {(float(r["level"]), r["draws"]) for r in dead} == {(0.0, "1"), (0.3, "4"), (1.0, "4")}
    assert len([r for r in rows if r["kind"] == "none"]) == 3      # the earlier rows kept
    by_level = {lv: [float(r["fitness"]) for r in dead if float(r["level"]) == lv]
                for lv in (0.0, 0.3, 1.0)}
    assert by_level[0.0] == recorded       # p = 0: no sonar dies, whatever the draw
    assert all(float(r["successes"]) == 0 for r in dead if float(r["level"]) == 1.0)
    # evaluate writes rows only; the report draws them, a figure per kind
    from embedrl.config import run_cli
    from embedrl.report.robustness import main as report
    assert run_cli(report, [str(folder / "robustness.csv"), "--stem", "robustness"]) == 0
    assert (folder / "robustness_dead.png").stat().st_size > 10_000
    assert (folder / "robustness_none_summary.csv").is_file()


@pytest.mark.parametrize("args, message", [
    (["faults=dead", "faults.p=0,1.5"], "faults.p = 1.5: expected a probability in [0, 1]"),
    (["faults=stuck", "faults.k=30"], "faults.k = 30: more than the 6 sonars"),
    (["faults=noise", "faults.sigma=-1"], "faults.sigma = -1.0: expected a finite number >= 0"),
    (["faults=rust", "faults.p=0.1"], "faults = 'rust': expected one of none, dead"),
    (["faults=dead", "faults.p=0.1", "methods=IBP.72"], "no finished run under"),
])
def test_evaluate_refuses_bad_values_and_writes_nothing(tmp_path, capsys, args, message):
    from embedrl.evolution import evolve
    run = ["arena=empty", "embedding=identity", "sensors=6", "runs=1", "max_evals=12",
           "sim.max_steps=200", *SMALL]
    evolve(compose(run), tmp_path / "r", show_progress=False)
    capsys.readouterr()
    assert _evaluate(tmp_path / "r", *args) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    assert message in err and err.strip().count("\n") == 0, err
    assert not (tmp_path / "r/robustness.csv").exists()


def test_half_level_interpolates_between_measured_levels():
    from embedrl.report.robustness import half_level
    # 0.5 -> 0.3 -> 0.2: half (0.25) is crossed between 0.1 and 0.2, halfway along
    assert half_level([0, 0.1, 0.2], [0.5, 0.3, 0.2]) == pytest.approx(0.15)
    assert half_level([0, 0.1, 0.2], [0.5, 0.2, 0.1]) == pytest.approx(0.1 * 0.25 / 0.3)
    assert half_level([0, 0.1], [0.5, 0.4]) is None            # never falls to half


def test_a_bug_in_building_faults_is_not_turned_into_a_user_error(monkeypatch):
    """faults_of passes on the UserError of a bad value, and nothing else: a ValueError of
    a bug keeps its traceback (it was once caught and shown as a user's mistake)."""
    from embedrl.config import UserError, compose
    from embedrl.sim import faults as faults_module
    cfg = compose(["faults=dead", "faults.p=1.5"])
    with pytest.raises(UserError, match="faults.p = 1.5"):
        faults_module.faults_of(cfg)

    def broken(*args, **kwargs):
        raise ValueError("a bug, not a bad value")
    monkeypatch.setattr(faults_module, "Faults", broken)
    with pytest.raises(ValueError, match="a bug") as raised:
        faults_module.faults_of(compose(["faults=dead"]))
    assert not isinstance(raised.value, UserError)
