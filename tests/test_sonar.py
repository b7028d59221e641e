"""cast_sonar on hand-worked cases, sensor subsets, and an independent reference."""

import math

import numpy as np
import pytest
import reference
import torch
from budget import scaled
from hypothesis import given, settings
from hypothesis import strategies as st

from embedrl.sim import Arena, cast_sonar, random_free_poses, sensor_offsets, sensor_subset


def arena_of(rects):
    # goal_x and starts only need to be valid; the sonar ignores them
    xs = [r[0] for r in rects] + [r[2] for r in rects]
    lo, hi = min(xs), max(xs)
    far = [[hi + 5, 0, hi + 6, 1]]
    return Arena.from_dict({"rects": rects + far, "goal_x": (lo + hi) / 2,
                            "starts": [[hi + 3, 10, 0]]})


def readings(arena, x, y, heading, n):
    pos = torch.tensor([[x, y]], dtype=torch.float64)
    return cast_sonar(arena, pos, torch.tensor([heading], dtype=torch.float64), n)[0]


def test_facing_a_wall_at_known_distance():
    # wall face at x = 1.5; robot at x = 0 facing +x: the ray travels 1.5 m, the body is 0.3
    arena = arena_of([[1.5, -5.0, 2.5, 5.0]])
    r = readings(arena, 0.0, 0.0, 0.0, 4)
    assert r[0].item() == pytest.approx(1.2, abs=1e-6)
    assert r[1:].tolist() == [1.5, 1.5, 1.5]  # left, back, right see nothing


def test_oblique_ray_to_wall():
    # 72 sensors: sensor 6 is at 30 degrees; wall at x = 1.3 -> t = 1.3 / cos 30
    arena = arena_of([[1.3, -5.0, 1.4, 5.0]])
    r = readings(arena, 0.0, 0.0, 0.0, 72)
    assert r[6].item() == pytest.approx(1.3 / math.cos(math.radians(30)) - 0.3, abs=1e-6)
    assert r[18].item() == 1.5  # pointing at +y: parallel to the wall


def test_out_of_range_and_touching_range():
    # face at 1.8 from the centre is exactly at range: reading 1.5, does not fire
    arena = arena_of([[1.8, -5.0, 2.0, 5.0]])
    assert readings(arena, 0.0, 0.0, 0.0, 4)[0].item() == pytest.approx(1.5)
    arena = arena_of([[1.9, -5.0, 2.0, 5.0]])
    assert readings(arena, 0.0, 0.0, 0.0, 4)[0].item() == 1.5


def test_corner_hit_by_diagonal_ray():
    # box with its corner at (1, 1): the 45-degree ray hits exactly the corner
    arena = arena_of([[1.0, 1.0, 3.0, 3.0]])
    r = readings(arena, 0.0, 0.0, 0.0, 8)
    assert r[1].item() == pytest.approx(math.sqrt(2) - 0.3, abs=1e-6)
    assert r[0].item() == 1.5 and r[2].item() == 1.5


def test_ray_that_just_misses_an_edge():
    # box from y = 1e-4 up: the ray along +x (y = 0) passes just below it
    arena = arena_of([[0.5, 1e-4, 1.0, 2.0]])
    assert readings(arena, 0.0, 0.0, 0.0, 4)[0].item() == 1.5
    # ... and one just touching it from below (y_min = 0) is hit
    arena = arena_of([[0.5, 0.0, 1.0, 2.0]])
    assert readings(arena, 0.0, 0.0, 0.0, 4)[0].item() == pytest.approx(0.2, abs=1e-6)


def test_nearest_of_two_boxes_and_closer_than_body():
    arena = arena_of([[1.0, -1.0, 1.2, 1.0], [0.35, -0.1, 0.4, 0.1]])
    r = readings(arena, 0.0, 0.0, 0.0, 4)
    assert r[0].item() == pytest.approx(0.05, abs=1e-6)


def test_heading_rotates_sensors_counter_clockwise():
    arena = arena_of([[-0.1, 1.0, 0.1, 1.2]])  # a post straight up (+y), 1 m away
    r = readings(arena, 0.0, 0.0, 0.0, 4)        # sensor 1 points left = +y
    assert r[1].item() == pytest.approx(0.7, abs=1e-6)
    r = readings(arena, 0.0, 0.0, math.pi / 2, 4)  # now sensor 0 points at +y
    assert r[0].item() == pytest.approx(0.7, abs=1e-6)


@pytest.mark.parametrize("n", [24, 12, 6, 4, 3])
def test_subsets_equal_every_kth_of_72(n):
    arena = Arena.load("collect")
    poses = random_free_poses(arena, 256, torch.Generator().manual_seed(n))
    full = cast_sonar(arena, poses[:, :2], poses[:, 2], 72)
    sub = cast_sonar(arena, poses[:, :2], poses[:, 2], n)
    assert torch.equal(sub, full[:, sensor_subset(n)])


def test_sensor_subset_indices_and_errors():
    assert sensor_subset(24)[:3].tolist() == [0, 3, 6]
    assert sensor_subset(3).tolist() == [0, 24, 48]
    with pytest.raises(ValueError, match="sensors = 5: expected a divisor of 72 "):
        sensor_subset(5)


@pytest.mark.parametrize("name", ["collect", "empty", "one_obstacle", "two_obstacles"])
@settings(max_examples=scaled(25), deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_against_reference_on_random_free_poses(name, seed, tally):
    arena = Arena.load(name)
    poses = random_free_poses(arena, 8, torch.Generator().manual_seed(seed))
    got = cast_sonar(arena, poses[:, :2], poses[:, 2], 72)
    rects = arena.rects.double().tolist()
    for b in range(len(poses)):
        x, y, h = poses[b].double().tolist()
        want = reference.sonar(rects, x, y, h, 72)
        np.testing.assert_allclose(got[b].double().numpy(), want, atol=1e-4)
    tally["sonar: random free poses x 72 sensors in the four arenas"] += len(poses) * 72


def test_float64_and_batch_independence():
    arena = Arena.load("collect")
    poses = random_free_poses(arena, 64, torch.Generator().manual_seed(1))
    batch = cast_sonar(arena, poses[:, :2], poses[:, 2], 72)
    single = torch.cat([cast_sonar(arena, p[None, :2], p[None, 2], 72) for p in poses])
    assert torch.equal(batch, single)
    f64 = cast_sonar(arena, poses[:, :2].double(), poses[:, 2].double(), 72)
    assert (f64 - batch.double()).abs().max() < 1e-4


@pytest.mark.parametrize("n", [72, 6, 3])
def test_equiangular_directions_given_per_robot_are_todays_readings(n):
    arena = Arena.load("two_obstacles")
    poses = random_free_poses(arena, 40, torch.Generator().manual_seed(n))
    per_robot = sensor_offsets(n)[None, :].expand(len(poses), -1)
    assert torch.equal(cast_sonar(arena, poses[:, :2], poses[:, 2], n, directions=per_robot),
                       cast_sonar(arena, poses[:, :2], poses[:, 2], n))


@pytest.mark.parametrize("name", ["empty", "one_obstacle", "two_obstacles"])
def test_per_robot_directions_against_reference(name):
    arena = Arena.load(name)
    gen = torch.Generator().manual_seed(len(name))
    poses = random_free_poses(arena, 16, gen)
    k = 4
    directions = (torch.rand(len(poses), k, generator=gen) * 2 - 1) * math.pi  # each its own
    got = cast_sonar(arena, poses[:, :2], poses[:, 2], k, directions=directions)
    rects = arena.rects.double().tolist()
    for b in range(len(poses)):
        x, y, h = poses[b].double().tolist()
        want = reference.sonar(rects, x, y, h, k, directions[b].double().tolist())
        np.testing.assert_allclose(got[b].double().numpy(), want, atol=1e-4)
    with pytest.raises(ValueError, match=r"directions of shape \[16, 3\]"):
        cast_sonar(arena, poses[:, :2], poses[:, 2], k, directions=directions[:, :3])
