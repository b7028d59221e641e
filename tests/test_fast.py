"""The fast loop against the reference loop, the float64 reference, and the exact rule.

- ``IncrementalNearestTwo`` must return exactly what brute force returns (float64 numpy,
  written here independently), on random walks, duplicates, tiny training sets.
- ``run_episodes_fast`` must give the reference loop's episodes (steps, outcome,
  evaluation) for the same genomes, up to float32 rounding: tests count the episodes that
  end differently and require them to be rare.
- With a constant action it must agree with ``tests/reference.py`` (float64, no shared code).
"""

import math
import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest
import reference
import torch

from embedrl.config import compose
from embedrl.evolution.engine import Engine, supports
from embedrl.evolution.evaluate import evaluate
from embedrl.evolution.loop import first_population
from embedrl.evolution.numba_backend.episodes import run_episodes_fast
from embedrl.evolution.numba_backend.incremental import brute_nearest_two
from embedrl.evolution.numba_backend.search import IncrementalNearestTwo
from embedrl.evolution.spec import RunSpec
from embedrl.policy import IBP
from embedrl.sim import Arena, Physics

SMALL = ["collect.pool=3000", "collect.n_d=400"]


def numpy_nearest_two(q, X):
    d = ((q[None, :].astype(np.float64) - X.astype(np.float64)) ** 2).sum(axis=1)
    order = np.argsort(d, kind="stable")
    return (order[0], order[1]) if len(order) > 1 else (order[0], order[0])


@pytest.mark.parametrize("n, D, K, step, copies", [
    (500, 72, 16, 0.01, 3), (500, 24, 64, 0.03, 3), (300, 6, 8, 0.05, 3),
    (40, 12, 64, 0.02, 3), (3, 4, 2, 0.1, 1),
    (400, 6, 16, 0.02, 120)])   # more copies than K: the all-ones rows of 6 sonars
def test_incremental_search_is_exact(n, D, K, step, copies):
    rng = np.random.default_rng(n + D + K)
    X = rng.random((n, D)).astype(np.float32)
    X[n // 2:n // 2 + copies - 1] = X[1]  # duplicates: ties go to the lower index
    robots = 6
    search = IncrementalNearestTwo(torch.from_numpy(X), robots, cached=K)
    q = X[rng.integers(0, n, robots)] + 0.01
    for _ in range(120):
        q = np.clip(q + step * rng.standard_normal(q.shape), 0, 1).astype(np.float32)
        if rng.random() < 0.05:
            q[0] = X[1]                     # exactly on a duplicated training reading
        pairs = search.query(np.arange(robots), q)
        for m in range(robots):
            want = numpy_nearest_two(q[m], X)
            assert tuple(pairs[m]) == tuple(want), (m, pairs[m], want)
            assert tuple(pairs[m]) == brute_nearest_two(q[m], X)
    assert search.queries == 120 * robots
    if n > K:
        assert 0 < search.hits < search.queries   # both paths were taken


@pytest.mark.parametrize("D, K, speed", [(72, 16, 0.002), (24, 64, 0.004), (6, 8, 0.01)])
def test_adopted_kept_sets_stay_exact(D, K, speed):
    """Readings on a curve (as a robot's readings lie on the manifold of poses), queries that
    walk along it: robots leave their kept sets often, and most take the kept set of the
    training reading they reached (``adopt``) instead of scanning."""
    rng = np.random.default_rng(D + K)
    n = 600
    angles = np.sort(rng.random(n)) * 2 * np.pi
    freq, offset = rng.integers(1, 4, D), rng.random(D) * 6
    X = (0.5 + 0.4 * np.sin(np.outer(angles, freq) + offset)
         + 0.002 * rng.standard_normal((n, D))).astype(np.float32)
    robots = 5
    search = IncrementalNearestTwo(torch.from_numpy(X), robots, cached=K)
    plain = IncrementalNearestTwo(torch.from_numpy(X), robots, cached=K, anchors=False)
    phase = rng.random(robots) * 2 * np.pi
    for _ in range(300):
        phase += speed * (1 + rng.random(robots))
        q = (0.5 + 0.4 * np.sin(np.outer(phase, freq) + offset)).astype(np.float32)
        q = q + (0.003 * rng.standard_normal(q.shape)).astype(np.float32)
        pairs = search.query(np.arange(robots), q)
        assert np.array_equal(pairs, plain.query(np.arange(robots), q))
        for m in range(robots):
            assert tuple(pairs[m]) == tuple(numpy_nearest_two(q[m], X)), m
    assert search.adopted > 0 and plain.adopted == 0
    assert search.queries - search.hits < plain.queries - plain.hits   # fewer scans


def _setup(arena, embedding, sensors, dim=2, runs=6, collected=72):
    cfg = compose([f"arena={arena}", f"embedding={embedding}", f"sensors={sensors}",
                   f"dim={dim}", f"runs={runs}", f"collect.sensors={collected}", *SMALL])
    emb, _ = RunSpec.from_config(cfg).fitted_embedding()
    policy = IBP(5, emb.dim)
    _, genomes = first_population(cfg.es, policy.n_params, cfg.seed, runs)
    return Arena.from_config(cfg.arena), emb, policy, genomes, cfg


@pytest.mark.parametrize("arena", ["empty", "one_obstacle", "two_obstacles"])
@pytest.mark.parametrize("embedding, sensors", [("isomap", 24), ("identity", 6)])
def test_fast_loop_gives_the_reference_episodes(arena, embedding, sensors):
    arena_, emb, policy, genomes, _ = _setup(arena, embedding, sensors, runs=4)
    physics = Physics(max_steps=1000)
    ref = evaluate(genomes, arena=arena_, sensors=sensors, embedding=emb, policy=policy,
                   physics=physics, engine=Engine(kind="reference"))
    fast = evaluate(genomes, arena=arena_, sensors=sensors, embedding=emb, policy=policy,
                    physics=physics, engine=Engine(kind="fast"))
    assert ref.engine == "reference" and fast.engine == "fast"
    r, f = ref.episodes, fast.episodes
    differ = (r.steps != f.steps) | (r.reached != f.reached) | (r.bumped != f.bumped)
    # decision edges (a reading on the range edge, a tie between instances) may differ by
    # float32 rounding; 240 to 280 episodes here, none differed when this test was written
    assert int(differ.sum()) <= 2, int(differ.sum())
    same = ~differ
    assert torch.allclose(r.reward[same], f.reward[same], rtol=0, atol=1e-6)
    assert torch.allclose(r.final_pose[same], f.final_pose[same], rtol=0, atol=2e-3)
    assert r.robot_steps == f.robot_steps or differ.any()
    assert r.steps.max() == 1000 and (r.reached.any() or r.bumped.any())  # not trivial
    if embedding != "identity":
        assert 0.5 < fast.search.hit_rate < 1


@pytest.mark.parametrize("embedding, sensors", [("isomap", 120), ("identity", 360)])
def test_fast_loop_serves_a_360_sonar_collection(embedding, sensors):
    """One ray a degree (identity: 1,805 genes) and 120 of them reduced: the reference
    loop's episodes, up to float32 rounding as above."""
    arena_, emb, policy, genomes, _ = _setup("two_obstacles", embedding, sensors, runs=2,
                                             collected=360)
    physics = Physics(max_steps=600)
    ref, fast = (evaluate(genomes, arena=arena_, sensors=sensors, embedding=emb,
                          policy=policy, physics=physics, engine=Engine(kind=kind))
                 for kind in ("reference", "fast"))
    r, f = ref.episodes, fast.episodes
    differ = (r.steps != f.steps) | (r.reached != f.reached) | (r.bumped != f.bumped)
    assert int(differ.sum()) <= 1, int(differ.sum())
    assert torch.allclose(r.reward[~differ], f.reward[~differ], rtol=0, atol=1e-6)
    assert r.bumped.any() and len(r.steps) == genomes.shape[0] * 5


def test_recorded_paths_follow_the_reference():
    arena_, emb, policy, genomes, _ = _setup("two_obstacles", "isomap", 24, runs=1)
    physics = Physics(max_steps=700)
    ref = evaluate(genomes[:3], arena=arena_, sensors=24, embedding=emb, policy=policy,
                   physics=physics, record=True, engine=Engine(kind="reference")).episodes
    fast = evaluate(genomes[:3], arena=arena_, sensors=24, embedding=emb, policy=policy,
                    physics=physics, record=True, engine=Engine(kind="fast")).episodes
    assert fast.trajectory.shape == ref.trajectory.shape == (int(ref.steps.max()) + 1, 15, 3)
    assert torch.allclose(fast.trajectory, ref.trajectory, atol=2e-3)
    assert torch.equal(fast.trajectory[-1], fast.final_pose)


@pytest.mark.parametrize("arena", ["one_obstacle", "two_obstacles"])
@pytest.mark.parametrize("action", [0.0, 0.3, 0.8])
def test_constant_action_matches_the_float64_reference(arena, action):
    arena_ = Arena.load(arena)
    cfg = compose(["embedding=identity", "sensors=6", *SMALL])
    emb, _ = RunSpec.from_config(cfg).fitted_embedding()
    policy = IBP(5, 6)
    genome = torch.tensor([[0.5] * 6 + [action]] * 5, dtype=torch.float32).reshape(1, -1)
    physics = Physics(max_steps=1200)
    starts = arena_.starts
    # (0.35 was left out: one of its episodes bumps at step 310 in float32, 309 in float64,
    # in the reference loop too: a decision edge, not a difference of the loops)
    ep, _ = run_episodes_fast(starts, genome, torch.zeros(5, dtype=torch.long), arena=arena_,
                              n_sensors=6, policy=policy, embedding=emb, physics=physics)
    rects = arena_.rects.double().numpy().tolist()
    for b in range(5):
        steps, reward, reached, bump = reference.episode(rects, arena_.goal_x,
                                                         starts[b].tolist(), 6, action,
                                                         max_steps=1200)
        assert int(ep.steps[b]) == steps and bool(ep.reached[b]) == reached
        assert bool(ep.bumped[b]) == bump
        assert math.isclose(float(ep.reward[b]), reward, rel_tol=1e-4, abs_tol=1e-7)


def test_fast_loop_is_repeatable_and_thread_count_free():
    if numba.config.NUMBA_NUM_THREADS >= 2:
        assert _same_episodes_on_one_and_all_threads() == "equal"
        return
    # a pool of one thread (make test's workers): the comparison runs in a process of two
    env = {**os.environ, "NUMBA_NUM_THREADS": "2"}
    code = ("import sys; sys.path.insert(0, 'tests'); import test_fast; "
            "print(test_fast._same_episodes_on_one_and_all_threads())")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         cwd=Path(__file__).parent.parent, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().splitlines()[-1] == "equal"


def _same_episodes_on_one_and_all_threads() -> str:
    arena_, emb, policy, genomes, _ = _setup("one_obstacle", "kpca", 12, runs=3)
    physics = Physics(max_steps=800)
    starts = arena_.starts.repeat(genomes.shape[0], 1)
    owner = torch.arange(starts.shape[0]) // 5
    before = numba.get_num_threads()
    assert numba.config.NUMBA_NUM_THREADS >= 2
    try:
        outs = []
        for threads in (1, numba.config.NUMBA_NUM_THREADS, 1):    # one, all there are, one
            numba.set_num_threads(threads)
            outs.append(run_episodes_fast(starts, genomes, owner, arena=arena_, n_sensors=12,
                                          policy=policy, embedding=emb, physics=physics))
    finally:
        numba.set_num_threads(before)
    for ep, stats in outs[1:]:
        assert torch.equal(ep.steps, outs[0][0].steps)
        assert torch.equal(ep.final_pose, outs[0][0].final_pose)
        assert torch.equal(ep.reward, outs[0][0].reward)
        assert stats == outs[0][1]
    return "equal"


def test_which_embeddings_the_fast_loop_serves():
    from embedrl.embedding import make_embedding
    cpu = torch.device("cpu")
    assert supports(make_embedding("isomap", dim=2), cpu)
    assert supports(make_embedding("identity"), cpu)
    assert supports(make_embedding("pca", dim=2), cpu)         # a plugin that writes _embed
    assert not supports(make_embedding("isomap", dim=2, projection="native"), cpu)
    assert not supports(make_embedding("isomap", dim=2, neighbors="approx"), cpu)
    assert supports(make_embedding("autoencoder", dim=2), cpu)  # trained in torch, line
    assert not supports(make_embedding("autoencoder", dim=2, projection="native"), cpu)
    assert not supports(make_embedding("isomap", dim=2), torch.device("meta"))


def test_auto_engine_runs_the_whole_loop(tmp_path):
    """The evolution loop on the fast engine end to end, and its config recorded."""
    from embedrl.evolution import evolve
    run = ["arena=two_obstacles", "embedding=kpca", "sensors=12", "dim=2", "runs=2",
           "max_evals=20", "sim.max_steps=600", *SMALL]
    result = evolve(compose(run), tmp_path / "r", show_progress=False)
    assert result.generations == 2
    assert "engine:\n  kind: auto\n  cached: 64" in (tmp_path / "r/config.yaml").read_text()
    ref = evolve(compose(run + ["engine.kind=reference"]), tmp_path / "ref",
                 show_progress=False)
    # same genomes in generation 1, same episodes: the same first rows (up to rounding)
    fast_rows = (tmp_path / "r/metrics.csv").read_text().splitlines()[1:3]
    ref_rows = (tmp_path / "ref/metrics.csv").read_text().splitlines()[1:3]
    for a, b in zip(fast_rows, ref_rows, strict=True):
        fa, fb = a.split(","), b.split(",")
        assert fa[:3] == fb[:3] and fa[8] == fb[8]
        assert np.allclose([float(v) for v in fa[3:7]], [float(v) for v in fb[3:7]],
                           atol=1e-6)
    assert ref.generations == 2
