"""Generated worlds (hypothesis, the ``ci`` profile of conftest.py: derandomized, bounded):
random valid arenas, rectangles, goal lines and start poses.

- ``cast_sonar`` is ``tests/reference.py``'s float64 sonar there;
- no robot ends a step overlapping a rectangle without that step reporting the bump, on
  the fast loop and on the reference loop;
- an episode's outcome and fitness do not depend on how the batch is laid out (the same
  robots in another order, or split over several batches), on either loop.

The counts of generated cases are printed at the end of the run (conftest.py).
"""

import math

import numpy as np
import reference
import torch
from budget import scaled
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from embedrl.evolution.numba_backend.episodes import run_episodes_fast
from embedrl.policy import IBP
from embedrl.sim import Arena, Physics, cast_sonar, random_free_poses, run_episodes

WALL = 0.2
RADIUS = 0.3


def _clearance(x, y, rects):
    return min(reference.point_rect(x, y, r) for r in rects)


@st.composite
def worlds(draw):
    """A walled box with up to five blocks, a goal line and five free start poses."""
    W = draw(st.floats(4.0, 14.0))
    H = draw(st.floats(3.0, 8.0))
    rects = [[-WALL, -WALL, W + WALL, 0.0], [-WALL, H, W + WALL, H + WALL],
             [-WALL, 0.0, 0.0, H], [W, 0.0, W + WALL, H]]
    for _ in range(draw(st.integers(0, 5))):
        x0 = draw(st.floats(0.0, W - 0.1))
        y0 = draw(st.floats(0.0, H - 0.1))
        w, h = draw(st.floats(0.05, 3.0)), draw(st.floats(0.05, 3.0))
        rects.append([x0, y0, min(x0 + w, W), min(y0 + h, H)])
    goal_x = draw(st.floats(0.2, W / 3))
    candidates = draw(st.lists(st.tuples(st.floats(goal_x + 0.4, W - 0.4),
                                         st.floats(0.4, H - 0.4),
                                         st.floats(-math.pi, math.pi)),
                               min_size=24, max_size=24))
    starts = [list(c) for c in candidates if _clearance(c[0], c[1], rects) > RADIUS + 0.05][:5]
    assume(len(starts) == 5)
    return Arena.from_dict({"rects": rects, "goal_x": goal_x, "starts": starts},
                           source="<generated>")


def _genomes(seed: int, n_sensors: int, count: int) -> torch.Tensor:
    """IBP genomes over raw readings: five instances, actions spread over [-0.2, 1.2]."""
    g = torch.Generator().manual_seed(seed)
    genomes = torch.rand(count, 5, n_sensors + 1, generator=g)
    genomes[..., -1] = genomes[..., -1] * 1.4 - 0.2
    return genomes.reshape(count, -1)


def _both_loops(arena, n, starts, genomes, owner, physics, record=False):
    policy = IBP(5, n)
    fast, _ = run_episodes_fast(starts, genomes, owner, arena=arena, n_sensors=n, policy=policy,
                                embedding=None, physics=physics, record=record)

    def act(robots, sonar):
        return policy.act_per_robot(genomes, owner[robots], sonar)

    ref = run_episodes(starts, act, arena=arena, n_sensors=n, physics=physics, record=record)
    return {"fast": fast, "reference": ref}


@settings(max_examples=scaled(60))
@given(world=worlds(), seed=st.integers(0, 2**31 - 1))
def test_sonar_in_generated_arenas_is_the_float64_reference(world, seed, tally):
    """Each world at its five starts and six random free poses, with 3, 6, 24 and 72 sonars
    (every count in every world: the readings checked are a fixed number a world)."""
    poses = torch.cat([world.starts, random_free_poses(world, 6, torch.Generator()
                                                       .manual_seed(seed))]).double()
    rects = world.rects.double().tolist()
    for n in (3, 6, 24, 72):
        got = cast_sonar(world, poses[:, :2], poses[:, 2], n)
        for b in range(len(poses)):
            want = reference.sonar(rects, *poses[b].tolist(), n)
            np.testing.assert_allclose(got[b].numpy(), want, atol=1e-9)
        tally["sonar: poses x sensors checked"] += len(poses) * n
    tally["sonar: generated arenas"] += 1


@settings(max_examples=scaled(12))
@given(world=worlds(), seed=st.integers(0, 2**31 - 1), n=st.sampled_from([3, 6, 12]))
def test_no_step_ends_inside_an_obstacle_without_a_bump(world, seed, n, tally):
    physics = Physics(max_steps=200)
    genomes = _genomes(seed, n, 4)
    starts = world.starts.repeat(4, 1)
    owner = torch.arange(20) // 5
    rects = world.rects.double().tolist()
    for loop, ep in _both_loops(world, n, starts, genomes, owner, physics, record=True).items():
        path = ep.trajectory.double()
        for b in range(20):
            end = int(ep.steps[b])
            # every step before the last: the centre is not within the radius of a rectangle
            # (1e-5 for float32's rounding of a centre that grazes one)
            inside = [t for t in range(1, end) if _clearance(*path[t, b, :2].tolist(), rects)
                      < RADIUS - 1e-5]
            assert not inside, (loop, b, inside[:3])
            last = _clearance(*path[end, b, :2].tolist(), rects)
            if last < RADIUS - 1e-5:
                assert bool(ep.bumped[b]), (loop, b, end, last)
            if bool(ep.bumped[b]):
                assert last < RADIUS + 1e-5, (loop, b, end, last)
        tally[f"bump test: {loop} loop episodes"] += 20


@settings(max_examples=scaled(8))
@given(world=worlds(), seed=st.integers(0, 2**31 - 1), n=st.sampled_from([3, 6, 12]),
       order=st.randoms(use_true_random=False), cut=st.integers(1, 29))
def test_outcomes_do_not_depend_on_the_batch_layout(world, seed, n, order, cut, tally):
    """Thirty robots in one batch, then in a shuffled order, then split in two batches:
    every robot's steps, outcome and fitness the same, bit for bit, on each loop."""
    physics = Physics(max_steps=150)
    genomes = _genomes(seed, n, 6)
    starts = world.starts.repeat(6, 1)
    owner = torch.arange(30) // 5
    perm = list(range(30))
    order.shuffle(perm)
    perm = torch.tensor(perm)
    whole = _both_loops(world, n, starts, genomes, owner, physics)
    shuffled = _both_loops(world, n, starts[perm], genomes, owner[perm], physics)
    parts = [_both_loops(world, n, starts[s], genomes, owner[s], physics)
             for s in (slice(0, cut), slice(cut, 30))]
    for loop in ("fast", "reference"):
        a, b = whole[loop], shuffled[loop]
        split = {k: torch.cat([getattr(p[loop], k) for p in parts])
                 for k in ("steps", "reached", "bumped", "reward")}
        for k in ("steps", "reached", "bumped", "reward"):
            assert torch.equal(getattr(b, k), getattr(a, k)[perm]), (loop, k, "shuffled")
            assert torch.equal(split[k], getattr(a, k)), (loop, k, "split")
        tally[f"batch layouts: {loop} loop episodes"] += 30 * 3
