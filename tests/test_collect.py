"""Stage 1: the collected readings."""

import torch

from embedrl.embedding.collect import collect_readings, readings_for, wander
from embedrl.sim import Arena, Physics
from embedrl.sim.sonar import sensor_subset

SMALL = {"arena": "collect", "robots": 16, "pool": 4000, "n_d": 500, "hold_min": 0.5,
         "hold_max": 2.0, "seed": 0}


def test_every_kept_reading_fires_and_is_scaled(tmp_path, monkeypatch):
    monkeypatch.setenv("EMBEDRL_CACHE", str(tmp_path))
    r = collect_readings(SMALL, Physics())
    assert r.shape == (500, 72) and r.dtype == torch.float32
    assert (r >= 0).all() and (r <= 1).all()
    assert (r < 1).any(dim=1).all()           # no reading where nothing fires
    assert len({tuple(row.tolist()) for row in r}) > 450  # sampled without replacement


def test_seeded_and_seed_matters(tmp_path, monkeypatch):
    monkeypatch.setenv("EMBEDRL_CACHE", str(tmp_path))
    a = wander(Arena.load("collect"), Physics(), robots=8, pool=500, seed=1)
    b = wander(Arena.load("collect"), Physics(), robots=8, pool=500, seed=1)
    c = wander(Arena.load("collect"), Physics(), robots=8, pool=500, seed=2)
    assert torch.equal(a, b) and not torch.equal(a[:100], c[:100])


def test_subsets_are_the_same_data(tmp_path, monkeypatch):
    monkeypatch.setenv("EMBEDRL_CACHE", str(tmp_path))
    r = collect_readings(SMALL, Physics())
    for n in (24, 12, 6, 4, 3):
        sub = readings_for(r, n)
        assert sub.shape == (500, n)
        assert torch.equal(sub, r[:, sensor_subset(n)])
    assert torch.equal(readings_for(r, 24)[:, 1], r[:, 3])
