"""Motion, bump, goal, time-out and evaluation: hand-worked steps and a plain reference."""

import math

import pytest
import reference
import torch

from embedrl.sim import Arena, Physics, SonarEnv, run_episodes
from embedrl.sim.world import evaluation, move

# An open field: far-away posts only give the arena its extent (goal_x must lie inside).
OPEN = {"rects": [[-10.0, -10.0, -9.9, -9.9], [30.0, 30.0, 30.1, 30.1]]}


def arena_with(rects, goal_x, starts):
    return Arena.from_dict({"rects": OPEN["rects"] + rects, "goal_x": goal_x, "starts": starts})


def constant(a):
    return lambda robots, sonar: torch.full((robots.numel(),), float(a))


def test_move_free_and_sensing():
    pose = torch.tensor([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]], dtype=torch.float64)
    out = move(pose, torch.tensor([1.0, 1.0], dtype=torch.float64), torch.tensor([False, True]))
    # free: 0.5 m/s * 0.05 s straight ahead, the action ignored
    assert out[0].tolist() == pytest.approx([0.025, 0.0, 0.0])
    # sensing: turn (1 - 0.5) * pi/2 rad/s for 0.05 s first, then 0.2 m/s * 0.05 s
    h = math.pi / 4 * 0.05
    assert out[1].tolist() == pytest.approx([0.01 * math.cos(h), 0.01 * math.sin(h), h])


def test_heading_stays_wrapped():
    pose = torch.tensor([[0.0, 0.0, math.pi - 1e-3]], dtype=torch.float64)
    out = move(pose, torch.tensor([1.0], dtype=torch.float64), torch.tensor([True]))
    assert -math.pi <= out[0, 2].item() < math.pi
    assert out[0, 2].item() == pytest.approx(math.pi - 1e-3 + math.pi / 4 * 0.05 - 2 * math.pi)


def test_evaluation_formula():
    e = evaluation(torch.tensor([True, False]), torch.tensor([80, 200]),
                   torch.tensor([0.9, 5.0], dtype=torch.float64), 1.0)
    assert e.tolist() == pytest.approx([0.1 + 1 / 80, -(1 / 200) * 4.0])


def test_goal_on_the_exact_step():
    # Heading pi, nothing in range: 0.025 m a step from x = 3.0123; x <= 1 first at step 81.
    arena = arena_with([], 1.0, [[3.0123, 0.0, math.pi]])
    ep = run_episodes(arena.starts, constant(0.5), arena=arena, n_sensors=72)
    assert ep.steps.item() == 81 and ep.reached.item() and not ep.bumped.item()
    assert ep.reward.item() == pytest.approx(0.1 + 1 / 81)


def test_bump_on_the_exact_step():
    # Wall face at x = 2.0123.  Free at 0.025 m/step while x <= 0.2123 (steps 1-9, x_9 = 0.225),
    # then sensing at 0.01 m/step: the disc overlaps when x > 1.7123, i.e. after 149 more steps.
    arena = arena_with([[2.0123, -5.0, 2.5, 5.0]], -1.0, [[0.0, 0.0, 0.0]])
    ep = run_episodes(torch.tensor([[0.0, 0.0, 0.0]]), constant(0.5), arena=arena, n_sensors=72)
    assert ep.steps.item() == 158 and ep.bumped.item() and not ep.reached.item()
    x = 0.225 + 0.01 * 149
    assert ep.final_pose[0, 0].item() == pytest.approx(x, abs=1e-4)
    assert ep.reward.item() == pytest.approx(-(1 / 158) * (x + 1.0), abs=1e-6)


def circling_arena():
    # 1 m from a wall, turning at full rate on a 0.25 m circle: always sensing, never bumping
    return arena_with([[-1.0, -5.0, -0.9, 5.0]], -5.0, [[0.1, 0.0, 0.0]])


def test_time_out_at_10000_steps():
    arena = circling_arena()
    ep = run_episodes(arena.starts, constant(1.0), arena=arena, n_sensors=12)
    assert ep.steps.item() == 10_000 and not ep.reached.item() and not ep.bumped.item()
    x = ep.final_pose[0, 0].item()
    assert ep.reward.item() == pytest.approx(-(1 / 10_000) * (x + 5.0))
    assert ep.robot_steps == 10_000


def test_env_truncates_at_max_steps():
    arena = circling_arena()
    # 1,000 steps, not SPEC's 10,000 (test_time_out_at_10000_steps): the same code path,
    # a tenth of torchrl's per-step cost
    env = SonarEnv(arena, sensors=12, batch_size=[1], physics=Physics(max_steps=1_000))
    td = env.rollout(1_005, lambda td: td.set("action", torch.ones(1, 1)))
    assert td.shape[-1] == 1_000
    last = td[..., -1]["next"]
    assert last["truncated"].item() and last["done"].item() and not last["terminated"].item()
    assert (td["next", "reward"][..., :-1] == 0).all()
    assert last["reward"].item() == pytest.approx(-(1 / 1_000) * (last["pose"][0, 0].item() + 5))


def test_finished_robots_are_held():
    arena = Arena.load("one_obstacle")
    ep = run_episodes(arena.starts, constant(0.5), arena=arena, n_sensors=12, record=True)
    traj = ep.trajectory
    for b in range(5):
        t = ep.steps[b].item()
        assert torch.equal(traj[t:, b], traj[t:t + 1, b].expand_as(traj[t:, b]))


@pytest.mark.parametrize("name", ["empty", "one_obstacle", "two_obstacles"])
@pytest.mark.parametrize("action", [0.0, 0.5, 0.8])
def test_env_episodes_against_reference(name, action):
    """Whole episodes with a fixed action: same end step and reward as the float64 reference."""
    arena = Arena.load(name)
    max_steps = 500
    env = SonarEnv(arena, sensors=24, batch_size=[5], physics=Physics(max_steps=max_steps))
    td = env.rollout(max_steps, lambda td: td.set("action", torch.full((5, 1), action)),
                     break_when_any_done=False)
    done = td["next", "done"][..., 0]
    rects = arena.rects.double().tolist()
    for b in range(5):
        want_t, want_r, reached, bumped = reference.episode(
            rects, arena.goal_x, arena.starts[b].double().tolist(), 24, action, max_steps)
        got_t = int(done[b].float().argmax()) + 1
        assert got_t == want_t, (b, got_t, want_t)
        assert td["next", "reward"][b, got_t - 1, 0].item() == pytest.approx(want_r, abs=1e-4)
        assert td["next", "truncated"][b, got_t - 1, 0].item() == (not reached and not bumped)


def test_run_episodes_matches_env():
    arena = Arena.load("two_obstacles")
    ep = run_episodes(arena.starts, constant(0.8), arena=arena, n_sensors=72,
                      physics=Physics(max_steps=400))
    env = SonarEnv(arena, sensors=72, batch_size=[5], physics=Physics(max_steps=400))
    td = env.rollout(400, lambda td: td.set("action", torch.full((5, 1), 0.8)),
                     break_when_any_done=False)
    steps = td["next", "done"][..., 0].float().argmax(dim=1) + 1
    assert steps.tolist() == ep.steps.tolist()
    rewards = td["next", "reward"][..., 0].sum(dim=1)
    assert torch.allclose(rewards, ep.reward, atol=1e-7)
