"""Evolved sensor allocation (``policy=allocation``): its genome, its rays, its episodes."""

import math

import numpy as np
import pytest
import torch

from embedrl.evolution.engine import Engine
from embedrl.evolution.evaluate import evaluate
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation
from embedrl.sim import Arena, Physics, sensor_offsets


def test_genome_layout_and_directions():
    policy = Allocation(k=3, n_instances=2)
    assert policy.n_params == 3 + (3 + 1) * 2
    genes = torch.tensor([[0.5, 0.5, 0.5, *[0.0] * 8], [0.75, 0.5, 0.25, *[0.0] * 8]])
    d = policy.directions(genes)
    assert torch.equal(d[0], sensor_offsets(3))           # x0 = 0.5: IBP.3's sensors, exactly
    want = [0.25 * 2 * math.pi, 2 * math.pi / 3, 2 * 2 * math.pi / 3 - 0.25 * 2 * math.pi]
    np.testing.assert_allclose(d[1].numpy(), want, rtol=1e-6)   # a quarter turn each way
    with pytest.raises(ValueError, match="Alloc.3 needs 11"):
        policy.directions(torch.zeros(1, 10))
    for bad in (0, 73, 2.0, True):
        with pytest.raises(ValueError, match="policy.k"):
            Allocation(k=bad)


@pytest.mark.parametrize("engine", ["reference", "fast"])
def test_equiangular_genes_give_the_episodes_of_ibp_k(engine):
    """Genes of 0.5 put the sensors where IBP.k has them: the same episodes, bit for bit."""
    arena, k = Arena.load("two_obstacles"), 4
    alloc = Allocation(k, 5)
    gen = torch.Generator().manual_seed(3)
    ibp_part = (0.5 + 0.3 * torch.randn(8, alloc.ibp.n_params, generator=gen)).float()
    genomes = torch.cat((torch.full((8, k), 0.5), ibp_part), dim=1)
    from embedrl.embedding.identity import Identity
    identity = Identity().fit(torch.rand(10, k))
    physics = Physics(max_steps=2_000)   # most random genomes circle: 2,000 steps tell
    a = evaluate(genomes, arena=arena, sensors=k, embedding=None, policy=alloc, physics=physics,
                 engine=Engine(kind=engine)).episodes
    b = evaluate(ibp_part, arena=arena, sensors=k, embedding=identity, policy=IBP(5, k),
                 physics=physics, engine=Engine(kind=engine)).episodes
    assert torch.equal(a.steps, b.steps) and torch.equal(a.reached, b.reached)
    assert torch.equal(a.reward, b.reward)


@pytest.mark.parametrize("arena", ["empty", "one_obstacle", "two_obstacles"])
def test_fast_loop_gives_the_reference_episodes_with_evolved_directions(arena):
    alloc = Allocation(3, 5)
    gen = torch.Generator().manual_seed(len(arena))
    genomes = (0.5 + 0.3 * torch.randn(24, alloc.n_params, generator=gen)).float()
    ref = evaluate(genomes, arena=Arena.load(arena), sensors=3, embedding=None, policy=alloc,
                   physics=Physics(), engine=Engine(kind="reference"))
    fast = evaluate(genomes, arena=Arena.load(arena), sensors=3, embedding=None, policy=alloc,
                    physics=Physics(), engine=Engine(kind="fast"))
    differ = (ref.episodes.steps != fast.episodes.steps) | \
        (ref.episodes.reached != fast.episodes.reached)
    assert int(differ.sum()) <= 2, int(differ.sum())        # float32 decision edges only
    assert (ref.fitness - fast.fitness).abs().max() < 1e-3


def test_allocation_runs_as_a_user_runs_it(tmp_path):
    import subprocess
    import sys
    args = ["policy=allocation", "policy.k=3", "arena=one_obstacle", "runs=2", "max_evals=8",
            "es.popsize=4", "sim.max_steps=300", f"hydra.run.dir={tmp_path}/run"]
    r = subprocess.run([sys.executable, "-m", "embedrl", *args], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "run"
    for name in ("metrics.csv", "best_genomes.csv", "learning_curve.png", "trajectories.png",
                 "checkpoint.pkl"):
        assert (out / name).is_file(), name
    assert "method: Alloc.3" in (out / "config.yaml").read_text()
    assert "Alloc.3 in one_obstacle" in r.stderr + r.stdout


@pytest.mark.parametrize("condition, method", [
    ("alloc3", "Alloc.3"), ("alloc6", "Alloc.6"), ("ibp4", "IBP.4"),
    ("isomap72_2", "Isomap.72.2"), ("isomap24_2", "Isomap.24.2")])
def test_allocation_experiment_names_its_conditions(condition, method):
    from embedrl.config import compose
    cfg = compose(["+experiment=allocation", f"+condition={condition}"], keep_hydra=True)
    params = cfg.hydra.sweeper.params
    assert params.arena == "one_obstacle,two_obstacles" and cfg.runs == 20
    assert len(params["+condition"].split(",")) == 8
    assert cfg.method == method
    assert (cfg.policy.kind == "allocation") == method.startswith("Alloc")
