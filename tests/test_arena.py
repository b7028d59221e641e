"""Arena files: the shipped ones load and keep off the range edge; bad ones say what is wrong."""

import pytest
import torch
import yaml

from embedrl.sim import Arena, ArenaError, cast_sonar

GOOD = {"rects": [[0, 0, 10, 0.2], [0, 3.8, 10, 4]], "goal_x": 1.0,
        "starts": [[9, 2, 3.14]]}


@pytest.mark.parametrize("name", ["collect", "empty", "one_obstacle", "two_obstacles"])
def test_shipped_arenas_load(name):
    arena = Arena.load(name)
    assert arena.rects.dtype == torch.float32 and arena.rects.shape[1] == 4
    assert arena.starts.shape == (5, 3)


@pytest.mark.parametrize("name", ["collect", "empty", "one_obstacle", "two_obstacles"])
def test_start_readings_keep_off_the_range_edge(name):
    # SPEC: no start reading within 0.01 of 1.5, so float32/float64 and CPU/CUDA agree
    arena = Arena.load(name)
    s = arena.starts.double()
    raw = cast_sonar(arena, s[:, :2], s[:, 2], 72, max_range=10.0)
    assert ((raw - 1.5).abs() > 0.01).all()


@pytest.mark.parametrize("name", ["empty", "one_obstacle", "two_obstacles"])
def test_task_corridors(name):
    arena = Arena.load(name)
    assert arena.bounds == pytest.approx((-0.2, -0.2, 12.2, 4.2))
    assert arena.goal_x == 1.0
    turns = sorted((arena.starts[:, 2] - torch.pi).tolist())
    assert turns == pytest.approx([-0.5, -0.25, 0.0, 0.25, 0.5], abs=1e-6)


def write(tmp_path, data, name="a.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return p


def test_load_from_path(tmp_path):
    arena = Arena.load(write(tmp_path, GOOD))
    assert arena.goal_x == 1.0 and arena.name == "a"


@pytest.mark.parametrize("key", ["rects", "goal_x", "starts"])
def test_missing_key(tmp_path, key):
    data = {k: v for k, v in GOOD.items() if k != key}
    with pytest.raises(ArenaError, match=f"missing key '{key}'"):
        Arena.load(write(tmp_path, data))


def test_rect_min_greater_than_max(tmp_path):
    data = GOOD | {"rects": [[0, 0, 10, 0.2], [5, 3, 4, 4]]}
    with pytest.raises(ArenaError, match=r"rects\[1\] .* has min > max"):
        Arena.load(write(tmp_path, data))


@pytest.mark.parametrize("start", [[5, 0.1, 0], [5, 0.5, 0], [5, 3.5, 1.0]])
def test_start_inside_or_touching(tmp_path, start):
    with pytest.raises(ArenaError, match=r"starts\[0\] .* inside or touching rects"):
        Arena.load(write(tmp_path, GOOD | {"starts": [start]}))


@pytest.mark.parametrize("goal_x", [-1.0, 10.0, 25.0])
def test_goal_outside(tmp_path, goal_x):
    with pytest.raises(ArenaError, match=f"goal_x = {goal_x} lies outside the arena"):
        Arena.load(write(tmp_path, GOOD | {"goal_x": goal_x}))


def test_malformed(tmp_path):
    with pytest.raises(ArenaError, match="not valid YAML"):
        Arena.load(write(tmp_path, "rects: [1, 2\n"))
    with pytest.raises(ArenaError, match=r"rects\[0\] .* expected 4 numbers"):
        Arena.load(write(tmp_path, GOOD | {"rects": [[0, 0, 1]]}))
    with pytest.raises(ArenaError, match="does not exist"):
        Arena.load(tmp_path / "missing.yaml")
    with pytest.raises(ArenaError, match="unknown arena 'mars'.*collect, empty"):
        Arena.load("mars")
