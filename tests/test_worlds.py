"""Generated worlds (``arena=generated``, ``sim/generate.py``) and the transfer of best
genomes to held-out worlds (``evaluate/transfer.py``).

The generator's path check is tested against hand-made corridors, and its worlds against an
independent check written here (reference.py's distance, an 8-connected 5 cm lattice, a
best-first search in plain Python: no raster or labelling shared with the package).
"""

import heapq
import math
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import reference
import yaml
from omegaconf import OmegaConf

from embedrl.config import UserError, compose
from embedrl.runs import read_transfer_rows
from embedrl.sim import Arena
from embedrl.sim.generate import HELD_OUT, WorldSpec, generate, held_out_seeds, path_exists

FRAME = [[-0.2, -0.2, 12.2, 0.0], [-0.2, 4.0, 12.2, 4.2], [-0.2, 0.0, 0.0, 4.0],
         [12.0, 0.0, 12.2, 4.0]]
START = [[10.9, 2.0, math.pi]]


def _independent_path(rects, start, goal_x, radius=reference.RADIUS, step=0.05):
    """Whether the robot's disc can go from start to x <= goal_x: a search over a lattice,
    the node of least x first (it heads for the goal line; where no path is, it has seen
    every reachable node before it says so, as a breadth-first search would)."""
    def free(x, y):
        return all(reference.point_rect(x, y, r) > radius for r in rects)

    x0 = min(r[0] for r in rects)
    y0 = min(r[1] for r in rects)
    i0, j0 = round((start[0] - x0) / step), round((start[1] - y0) / step)
    seen, todo = {(i0, j0)}, [(i0, j0)]
    cache = {}
    while todo:
        i, j = heapq.heappop(todo)
        x, y = x0 + i * step, y0 + j * step
        if x <= goal_x:
            return True
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                n = (i + di, j + dj)
                if n in seen:
                    continue
                if n not in cache:
                    cache[n] = free(x0 + n[0] * step, y0 + n[1] * step)
                # the edge's midpoint too: a diagonal must not cut a corner
                if cache[n] and free(x + di * step / 2, y + dj * step / 2):
                    seen.add(n)
                    heapq.heappush(todo, n)
    return False


@pytest.mark.parametrize("gap, passes", [(0.65, False), (0.9, True)])
def test_the_path_check_needs_a_gap_wider_than_the_disc_and_its_margin(gap, passes):
    # two wall blocks at x 6..7 leave a gap of `gap` m; the disc with margin is 0.7 m wide
    lower, upper = [6.0, 0.0, 7.0, 2.0 - gap / 2], [6.0, 2.0 + gap / 2, 7.0, 4.0]
    assert path_exists(FRAME + [lower, upper], START, 1.0, 0.35) is passes
    assert _independent_path(FRAME + [lower, upper], START[0], 1.0, radius=0.35) is passes


def test_a_block_across_the_corridor_leaves_no_path():
    assert not path_exists(FRAME + [[6.0, 0.0, 6.5, 4.0]], START, 1.0, 0.35)
    assert path_exists(FRAME, START, 1.0, 0.35)


def test_fifty_worlds_are_valid_and_solvable_by_an_independent_check():
    redraws = 0
    for seed in range(50):
        world = generate(WorldSpec(seed=seed, obstacles=1 + seed % 4))
        redraws += world.redraws
        arena = Arena.from_dict(world.data)       # SPEC's rules: starts free, goal inside
        rects = arena.rects.double().tolist()
        assert len(rects) == 4 + 1 + seed % 4
        for start in world.data["starts"]:
            assert min(reference.point_rect(start[0], start[1], r) for r in rects) \
                > reference.RADIUS
            assert _independent_path(rects, start, world.data["goal_x"]), (seed, start)
    assert redraws < 50                            # most draws pass at once


def test_a_seed_gives_one_world_on_any_machine():
    a, b = (yaml.safe_dump(generate(WorldSpec(seed=3)).data) for _ in range(2))
    assert a == b
    # pinned: numpy's PCG64 doubles, rounded to centimetres, are the same everywhere
    assert generate(WorldSpec(seed=3)).data["rects"][4:] == [[6.14, 0.18, 6.88, 2.3],
                                                              [6.99, 0.0, 7.88, 1.22]]
    assert generate(WorldSpec(seed=4)).data["rects"] != generate(WorldSpec(seed=3)).data["rects"]
    assert Arena.generate(3).name == "generated-o2-s3"


def test_the_config_draws_the_world_and_names_its_folder():
    cfg = compose(["arena=generated", "arena.seed=5", "arena.obstacles=3"])
    arena = Arena.from_config(cfg.arena)
    assert cfg.arena.name == cfg.arena.folder == arena.name == "generated-o3-s5"
    assert arena.rects.shape == (7, 4)
    assert arena.rects.tolist() == Arena.generate(5, obstacles=3).rects.tolist()
    # the YAML's defaults are the generator's
    data = OmegaConf.to_container(compose(["arena=generated"]).arena, resolve=True)
    assert WorldSpec.from_dict(data) == WorldSpec()


@pytest.mark.parametrize("override, message", [
    ("arena.obstacles=-1", "arena.obstacles = -1: expected an integer from 0 to 12"),
    ("arena.obstacles=two", "arena.obstacles = 'two'"),
    ("arena.seed=-3", "arena.seed = -3: expected an integer >= 0"),
    ("arena.zone=[1,2,3]", "arena.zone = [1, 2, 3]: expected 2 numbers"),
    ("arena.free_share=2", "arena.free_share = 2: expected a probability"),
    ("+arena.blocks=3", "unknown key(s) blocks"),
])
def test_bad_generated_worlds_are_one_line(override, message):
    from embedrl.evolution.validate import validate
    with pytest.raises(UserError, match=re.escape(message)):
        validate(compose(["arena=generated", override]))


def test_an_impossible_world_says_what_would_pass(monkeypatch):
    from embedrl.sim import generate
    monkeypatch.setattr(generate, "MAX_DRAWS", 40)      # 1,000 draws take half a minute
    with pytest.raises(UserError, match="no solvable world in 40 draws of 12 blocks"):
        Arena.generate(0, obstacles=12, block_length=[3.5, 4.0])


def test_held_out_seeds_lie_above_every_training_seed():
    seeds = held_out_seeds(2, 100)
    assert seeds.min() >= HELD_OUT and len(set(seeds.tolist())) == 100
    assert not set(seeds.tolist()) & set(held_out_seeds(1, 100).tolist())


def test_a_run_in_a_generated_world_resumes_after_sigkill_to_the_same_bytes(tmp_path, tally):
    from embedrl.evolution.loop import evolve
    args = ["arena=generated", "arena.seed=7", "embedding=identity", "sensors=6", "runs=2",
            "max_evals=56", "sim.max_steps=400", "collect.pool=3000", "collect.n_d=400"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "NUMBA_NUM_THREADS": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "embedrl", *args], cwd=tmp_path, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    folder = tmp_path / "outputs" / "generated-o2-s7" / "IBP.6" / "seed0"
    metrics = folder / "metrics.csv"
    deadline = time.time() + 300
    while time.time() < deadline and not (
            metrics.is_file() and len(metrics.read_text().splitlines()) >= 5):
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL, err[-2000:]
    assert len(metrics.read_text().splitlines()) < 9, "finished before it was killed"
    cfg = compose(args)
    evolve(cfg, folder, show_progress=False)                # started again
    evolve(cfg, tmp_path / "whole", show_progress=False)
    for name in ("metrics.csv", "best_genomes.csv", "fitness.npy"):
        assert (folder / name).read_bytes() == (tmp_path / "whole" / name).read_bytes(), name
    tally["resume: a run in a generated world killed (SIGKILL), resumed to the same bytes"] += 1


def _report(folder, *args) -> list:
    """``python -m embedrl.report.transfer FOLDER ARGS`` in this process: the report's files."""
    from embedrl.report.transfer import main as report
    report([str(folder), *args])
    return sorted(folder.glob("transfer*.*"))


def test_transfer_writes_a_row_per_run_and_world_and_resumes(tmp_path):
    from embedrl.evaluate import transfer
    from embedrl.evolution.loop import evolve
    args = ["arena=one_obstacle", "embedding=identity", "sensors=6", "runs=2", "max_evals=28",
            "sim.max_steps=300", "collect.pool=3000", "collect.n_d=400"]
    evolve(compose(args), tmp_path / "one_obstacle" / "IBP.6", show_progress=False)
    options = {"worlds": "generated", "worlds.count": "3", "worlds.seed": "1"}
    written = transfer.evaluate_folder(tmp_path, options)
    assert [p.name for p in written] == ["transfer_runs.csv"]      # rows only: evaluate's
    rows = read_transfer_rows(tmp_path / "transfer_runs.csv")
    assert len(rows) == 2 * 3 and {r["world"] for r in rows} == {0, 1, 2}
    written = _report(tmp_path, "--worlds-seed", "1")
    for r in rows:
        assert r["goals"] + r["bumps"] + r["timeouts"] == r["starts"] == 5
    # the summary is the mean over runs of each run's mean over the worlds
    summary = np.genfromtxt(tmp_path / "transfer.csv", delimiter=",", names=True,
                            dtype=None, encoding=None)
    runs = [np.mean([r["fitness"] for r in rows if r["run"] == k]) for k in (0, 1)]
    assert math.isclose(float(summary["mean"]), np.mean(runs), abs_tol=1e-4)
    assert {p.name for p in written} >= {"transfer.csv", "transfer.png", "transfer.md"}
    # a second call finds the job done for these worlds: nothing is evaluated again
    before = (tmp_path / "transfer_runs.csv").read_bytes()
    transfer.evaluate_folder(tmp_path, options)
    assert (tmp_path / "transfer_runs.csv").read_bytes() == before
    with pytest.raises(UserError, match="worlds.count = '0': expected an integer from 1"):
        transfer.evaluate_folder(tmp_path, {**options, "worlds.count": "0"})


def test_transfer_reads_each_best_genome_of_an_online_run_through_its_own_embedding(tmp_path):
    import dataclasses

    import torch

    from embedrl.cache import dumps, loads
    from embedrl.evaluate import transfer
    from embedrl.evolution.loop import evolve
    from embedrl.evolution.rebuild import best_genomes, condition_of, run_embeddings
    args = ["arena=one_obstacle", "embedding=isomap", "sensors=12", "dim=2", "runs=3",
            "es.popsize=4", "max_evals=20", "sim.max_steps=300", "collect.pool=3000",
            "collect.n_d=300", "online=align", "online.every=1", "online.fresh=60"]
    folder = tmp_path / "one_obstacle" / "Isomap.12.2+align"
    result = evolve(compose(args), folder, show_progress=False)
    options = {"worlds": "generated", "worlds.count": "2", "worlds.seed": "1"}
    transfer.evaluate_folder(tmp_path, options)
    rows = read_transfer_rows(tmp_path / "transfer_runs.csv")
    assert len(rows) == 3 * 2
    kept, (trained, genomes) = run_embeddings(folder), best_genomes(folder)
    assert len(kept) == 3
    condition = condition_of(folder, refitted=True)

    def through(here, emb, r):
        genome = torch.as_tensor(genomes[r:r + 1], dtype=torch.float32)
        return float((here if emb is None else here.with_embedding(emb)).evaluate(
            genome).fitness[0])

    # the invariant: a best genome read through the embedding it scored under earns its
    # recorded best again, by simulation; through the last refit (which no generation used)
    # it does not, for some run
    assert [through(condition, kept[r], r) for r in range(3)] == list(trained)
    assert any(through(condition, result.run_embeddings[r], r) != trained[r] for r in range(3))
    world = transfer.Worlds(count=2, seed=1).arenas()[1]
    here = dataclasses.replace(condition, arena=world)
    for r in range(3):
        row = next(x for x in rows if (x["run"], x["world"]) == (r, 1))
        assert row["fitness"] == through(here, kept[r], r)
    # a checkpoint written before it kept them is refused, not read through the last refit
    saved = loads((folder / "checkpoint.pkl").read_bytes())
    del saved["best_embeddings"]
    (folder / "checkpoint.pkl").write_bytes(dumps(saved))
    with pytest.raises(UserError, match="before checkpoints kept the embedding each best "
                       "genome scored under: run the job again"):
        run_embeddings(folder)
    (folder / "checkpoint.pkl").unlink()                     # as a committed round
    (tmp_path / "transfer_runs.csv").unlink()
    with pytest.raises(UserError, match="only checkpoint.pkl holds them.*run the job again"):
        transfer.evaluate_folder(tmp_path, options)


def test_transfer_pairs_each_rule_by_hand():
    from embedrl.report.transfer import pairs
    keys = {("two_obstacles", m) for m in ("IBP.72", "IBP.24", "Isomap.72.2", "Isomap.24.2")} \
        | {("gen", m) for m in ("IBP.72", "Isomap.72.2", "Isomap.72.2+align", "KernelPCA.6.2")}
    got = {(a, b, rule) for a, b, rule in pairs(keys)}
    assert got == {(("gen", "Isomap.72.2"), ("gen", "IBP.72"), "against the raw sonars"),
                   (("gen", "Isomap.72.2+align"), ("gen", "Isomap.72.2"), "against its base"),
                   (("two_obstacles", "Isomap.24.2"), ("two_obstacles", "IBP.24"),
                    "against the raw sonars"),
                   (("two_obstacles", "Isomap.72.2"), ("two_obstacles", "IBP.72"),
                    "against the raw sonars")}
    across = set(pairs(keys, "two_obstacles")) - set(pairs(keys))
    rule = "against training in two_obstacles"
    assert across == {(("gen", "IBP.72"), ("two_obstacles", "IBP.72"), rule),
                      (("gen", "Isomap.72.2"), ("two_obstacles", "Isomap.72.2"), rule)}
    with pytest.raises(UserError, match="against = 'one_obstacle': expected a trained arena "
                       "of these runs, one of gen, two_obstacles"):
        pairs(keys, "one_obstacle")


DISTRIBUTION = ["arena=generated", "arena.seed=2", "arena.per_generation=2",
                "embedding=identity", "sensors=6", "runs=2", "sim.max_steps=300",
                "collect.pool=3000", "collect.n_d=400"]


def test_transfer_counts_the_worlds_a_trained_fitness_sums(tmp_path):
    from embedrl.evaluate import transfer
    from embedrl.evolution.loop import evolve
    evolve(compose(DISTRIBUTION + ["max_evals=14"]), tmp_path / "generated-o2-s2-k2" / "IBP.6",
           show_progress=False)
    transfer.evaluate_folder(tmp_path, {"worlds": "generated", "worlds.count": "1"})
    _report(tmp_path)
    summary = np.genfromtxt(tmp_path / "transfer.csv", delimiter=",", names=True,
                            dtype=None, encoding=None)
    assert int(summary["trained_worlds"]) == 2      # the held-out mean is of one world
    # the markdown's trained-in fitness is a world's share of the sum over 2
    cell = (tmp_path / "transfer.md").read_text().splitlines()[2].split("|")[-2]
    assert float(cell) == pytest.approx(float(summary["trained_mean"]) / 2, abs=1e-3)


def test_a_distribution_of_worlds_sums_each_genome_over_the_generations_worlds(tmp_path):
    from embedrl.evolution.loop import evolve, first_population
    from embedrl.sim.generate import training_seeds
    cfg = compose(DISTRIBUTION + ["max_evals=14"])            # one generation of 14
    result = evolve(cfg, tmp_path / "r", show_progress=False)
    assert cfg.arena.name == "generated-o2-s2-k2"
    record = np.load(tmp_path / "r" / "fitness.npy")           # [generations, runs, popsize]
    condition = result.condition
    _, flat = first_population(cfg.es, condition.policy.n_params, 0, 2)
    seeds = training_seeds(2, 1, 2)
    assert len(set(seeds.tolist()) | {2}) == 3                 # two fresh worlds, not seed 2's
    assert not set(seeds.tolist()) & set(training_seeds(2, 2, 2).tolist())
    # independently: each world built by its seed, the whole population evaluated in it
    total = sum(condition.with_arena(Arena.generate(int(s))).evaluate(flat).fitness.numpy()
                for s in seeds)
    np.testing.assert_allclose(record[0].reshape(-1), total, rtol=0, atol=1e-12)
    alone = condition.evaluate(flat).fitness.numpy()           # the seed's own world
    assert not np.allclose(alone, total)


def test_a_distribution_of_worlds_replays_from_its_fitness_record(tmp_path):
    import shutil

    from embedrl.evolution.loop import evolve
    evolve(compose(DISTRIBUTION + ["max_evals=28"]), tmp_path / "r", show_progress=False)
    kept = tmp_path / "kept"
    kept.mkdir()
    for name in ("metrics.csv", "best_genomes.csv", "config.yaml", "fitness.npy"):
        shutil.copy(tmp_path / "r" / name, kept / name)        # no checkpoint: a replay
    evolve(compose(DISTRIBUTION + ["max_evals=42"]), kept, show_progress=False)
    evolve(compose(DISTRIBUTION + ["max_evals=42"]), tmp_path / "fresh", show_progress=False)
    for name in ("metrics.csv", "best_genomes.csv", "fitness.npy"):
        assert (kept / name).read_bytes() == (tmp_path / "fresh" / name).read_bytes(), name


def test_every_shipped_arena_loads_by_name():
    names = Arena.names()
    assert {"generated", "generated_k4", "two_obstacles"} <= set(names)
    assert Arena.load("generated_k4").name == "generated-o2-s0-k4"
    assert Arena.load("generated").rects.tolist() == Arena.generate(0).rects.tolist()
    for name in names:
        assert Arena.load(name).starts.shape[1] == 3
