"""Stage 1: the collected readings."""

import json

import pytest
import torch

from embedrl.embedding.collect import collect_readings, readings_for, wander
from embedrl.sim import Arena, Physics, cast_sonar, random_free_poses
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


def test_a_collection_robot_of_360_sonars(tmp_path, monkeypatch):
    """``collect.sensors``: the same wandering with another ray count; every 5th of 360 rays
    points where the 72-sonar robot's do (the same angles, bit for bit), so a reading's
    every 5th column is what 72 sonars at that pose would read."""
    monkeypatch.setenv("EMBEDRL_CACHE", str(tmp_path))
    r = collect_readings({**SMALL, "sensors": 360}, Physics())
    assert r.shape == (500, 360) and (r < 1).any(dim=1).all()
    assert readings_for(r, 120).shape == (500, 120)
    assert torch.equal(readings_for(r, 72), r[:, ::5])
    assert torch.equal(readings_for(r, 72)[:, 1], r[:, 5])
    arena = Arena.load("collect")
    pose = random_free_poses(arena, 64, torch.Generator().manual_seed(3))
    many = cast_sonar(arena, pose[:, :2], pose[:, 2], 360)
    few = cast_sonar(arena, pose[:, :2], pose[:, 2], 72)
    assert torch.equal(many[:, ::5], few)
    with pytest.raises(ValueError, match="sensors = 7: expected a divisor of 360 "):
        readings_for(r, 7)


def test_the_72_sonar_default_keeps_its_cache_key(tmp_path, monkeypatch):
    """collect.sensors=72 written out or left out: one entry, the one made before the key
    existed (its parts had no ``sensors``)."""
    monkeypatch.setenv("EMBEDRL_CACHE", str(tmp_path))
    a = collect_readings(SMALL, Physics())
    entries = sorted(p.name for p in tmp_path.rglob("*") if p.is_file())
    b = collect_readings({**SMALL, "sensors": 72}, Physics())
    assert torch.equal(a, b) and sorted(p.name for p in tmp_path.rglob("*")
                                        if p.is_file()) == entries
    meta = json.loads(next(tmp_path.rglob("*.json")).read_text())
    assert meta["collect"] == SMALL                     # the parts before collect.sensors
