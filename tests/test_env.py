"""SonarEnv as a torchrl EnvBase: specs, seeding, partial resets, rollouts."""

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from embedrl.sim import Arena, SonarEnv, cast_sonar


@pytest.mark.parametrize("sensors", [72, 6])
def test_check_env_specs(sensors):
    check_env_specs(SonarEnv("one_obstacle", sensors=sensors, batch_size=[7]))


def test_reset_places_robots_at_starts_mod_5():
    env = SonarEnv("empty", sensors=72, batch_size=[12])
    td = env.reset()
    starts = Arena.load("empty").starts
    assert torch.equal(td["pose"], starts[torch.arange(12) % 5])
    want = cast_sonar(env.arena, td["pose"][:, :2], td["pose"][:, 2], 72) / 1.5
    assert torch.equal(td["sonar"], want)
    assert td["sonar"].shape == (12, 72) and not td["done"].any()


def test_partial_reset_only_touches_masked_robots():
    env = SonarEnv("empty", sensors=12, batch_size=[4])
    td = env.reset()
    for _ in range(5):
        td = env.step(td.set("action", torch.full((4, 1), 0.9)))["next"]
    moved = td["pose"].clone()
    mask = torch.tensor([True, False, True, False])[:, None]
    out = env.reset(td.clone().set("_reset", mask))  # as torchrl's rollout calls it
    starts = env.arena.starts
    assert torch.equal(out["pose"][0], starts[0]) and torch.equal(out["pose"][2], starts[2])
    assert torch.equal(out["pose"][1], moved[1]) and torch.equal(out["pose"][3], moved[3])
    # the simulator's own state agrees: the next step moves robot 1 on from where it was
    nxt = env.step(out.set("action", torch.full((4, 1), 0.5)))["next"]
    assert (nxt["pose"][1, :2] - moved[1, :2]).norm() < 0.03


def test_rollout_with_a_policy_module():
    from tensordict.nn import TensorDictModule
    env = SonarEnv("two_obstacles", sensors=24, batch_size=[5])
    net = torch.nn.Sequential(torch.nn.Linear(24, 1), torch.nn.Sigmoid())
    policy = TensorDictModule(net, in_keys=["sonar"], out_keys=["action"])
    td = env.rollout(40, policy)
    assert td.shape == (5, 40) or td["next", "done"].any()
    assert ((td["action"] >= 0) & (td["action"] <= 1)).all()


def test_seeded_random_starts_repeat():
    a = SonarEnv("collect", sensors=6, batch_size=[16], random_starts=True)
    b = SonarEnv("collect", sensors=6, batch_size=[16], random_starts=True)
    a.set_seed(3)
    b.set_seed(3)
    assert torch.equal(a.reset()["pose"], b.reset()["pose"])
    b.set_seed(4)
    assert not torch.equal(a.reset()["pose"], b.reset()["pose"])


def test_bad_arguments():
    with pytest.raises(ValueError, match="sensors = 5: expected a divisor of 72 "):
        SonarEnv("empty", sensors=5, batch_size=[2])
    with pytest.raises(ValueError, match="unknown arena 'nowhere'"):
        SonarEnv("nowhere", sensors=6, batch_size=[2])
    with pytest.raises(ValueError, match="sensors = 7: expected a divisor of 360 "):
        SonarEnv("empty", sensors=7, batch_size=[2], collect_sensors=360)


@pytest.mark.parametrize("sensors", [360, 120])
def test_a_ray_a_degree(sensors):
    """Sonars of a 360-sonar collection robot: torchrl's spec check, and the readings of
    one ray a degree at the rays 120 sonars share with it."""
    env = SonarEnv("one_obstacle", sensors=sensors, batch_size=[3], collect_sensors=360)
    check_env_specs(env)
    full = SonarEnv("one_obstacle", sensors=360, batch_size=[3], collect_sensors=360)
    seen, all_rays = env.reset()["sonar"], full.reset()["sonar"]
    assert seen.shape == (3, sensors)
    assert torch.equal(seen, all_rays[:, :: 360 // sensors])


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_matches_cpu():
    arena = Arena.load("collect")
    from embedrl.sim import random_free_poses
    poses = random_free_poses(arena, 512, torch.Generator().manual_seed(0))
    cpu = cast_sonar(arena, poses[:, :2], poses[:, 2], 72)
    gpu = cast_sonar(arena.to("cuda"), poses[:, :2].cuda(), poses[:, 2].cuda(), 72)
    assert (gpu.cpu() - cpu).abs().max() < 1e-4
