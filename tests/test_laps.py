"""Lap skipping (``engine.laps``): the same episodes as the loop that senses every step.

- hand-made genomes: a robot that circles at the largest turn is skipped after one lap and
  ends bit for bit as without skipping, and as the independent float64 reference says; a
  circle whose lap is no whole number of steps, and a slow spiral into a wall that comes
  back each lap within three times the tolerance, are not skipped and end as before;
- ``laps.closed`` on poses made by hand: what closes a lap and what does not;
- the committed grid: ``engine.laps=off`` gives its fitness records bit for bit, and
  skipping gives every outcome of them and their fitness;
- nothing is skipped under faults or where poses are recorded.
"""

import math

import numpy as np
import pytest
import reference
import torch

from embedrl.evolution.engine import Engine
from embedrl.evolution.evaluate import evaluate
from embedrl.evolution.numba_backend import laps
from embedrl.evolution.numba_backend.episodes import run_episodes_fast
from embedrl.evolution.numba_backend.robot import make_robots
from embedrl.policy import IBP
from embedrl.sim import Arena, Physics
from embedrl.sim.faults import Faults

N = 6
POLICY = IBP(5, N)
ONE = torch.zeros(1, dtype=torch.long)


def constant(action: float) -> torch.Tensor:
    """One genome whose five instances all act ``action``."""
    return torch.tensor([[0.5] * N + [action]] * 5, dtype=torch.float32).reshape(1, -1)


def both(arena, starts, genomes, owner, physics=None, **kw):
    physics = physics or Physics()
    off = run_episodes_fast(starts, genomes, owner, arena=arena, n_sensors=N, policy=POLICY,
                            embedding=None, physics=physics, **kw, engine=Engine(laps="off"))
    skip = run_episodes_fast(starts, genomes, owner, arena=arena, n_sensors=N, policy=POLICY,
                             embedding=None, physics=physics, **kw, engine=Engine(laps="skip"))
    return off, skip


def test_a_circle_at_the_largest_turn_is_skipped_and_ends_as_without():
    """Near the corridor's end wall every start fires at once; at action 1 the robot turns
    pi/80 a step and is back after 160 steps: skipped from step 161 to 10,000."""
    arena = Arena.load("empty")
    (off, _), (skip, stats) = both(arena, arena.starts, constant(1.0), ONE.repeat(5))
    assert stats.skipped_episodes == 5 and stats.skipped == 5 * (10_000 - 2 * 160)
    assert stats.rewound == 0
    for name in ("steps", "reached", "bumped", "reward", "final_pose"):
        assert torch.equal(getattr(skip, name), getattr(off, name)), name
    assert skip.robot_steps == off.robot_steps == 50_000
    rects = arena.rects.double().numpy().tolist()
    for b in (0, 3):        # and the float64 reference agrees: a time-out, the same place
        steps, reward, reached, bump = reference.episode(rects, arena.goal_x,
                                                         arena.starts[b].tolist(), N, 1.0)
        assert (steps, reached, bump) == (10_000, False, False)
        assert math.isclose(float(skip.reward[b]), reward, abs_tol=1e-7)


def test_a_lap_of_no_whole_number_of_steps_is_not_skipped():
    """At action 0.95 the lap is 177.8 steps: no pose comes back, nothing is skipped (later
    laps visit poses between the first lap's steps, where another action may lie)."""
    arena = Arena.load("one_obstacle")
    (off, _), (skip, stats) = both(arena, arena.starts, constant(0.95), ONE.repeat(5))
    assert stats.skipped == 0
    assert torch.equal(skip.reward, off.reward) and torch.equal(skip.steps, off.steps)


# a slow spiral, found by searching two-instance genomes: instance 0 (action 1) circles at
# the largest turn, instance 1 (action 0.9999) takes a few steps a lap, and the circle drifts
# 2.9e-5 m a lap towards the wall it started 0.4 mm from, until it bumps at step 8,640
SPIRAL = [[0.31664932, 0.3245195, 1.0, 1.0, 1.0, 1.0, 1.0],
          [0.24259283, 0.3305676, 1.0300628, 0.99927974, 1.0021181, 1.0695953, 0.9999]]
SPIRAL_START = [6.0, 0.30042532, 0.0]


def test_a_slow_spiral_into_a_wall_is_not_skipped():
    arena = Arena.load("empty")
    genome = torch.full((5, N + 1), 5.0)         # instances 2 to 4 far away: never active
    genome[:2] = torch.tensor(SPIRAL)
    genome = genome.reshape(1, -1)
    start = torch.tensor([SPIRAL_START])
    off_rec, _ = run_episodes_fast(start, genome, ONE, arena=arena, n_sensors=N, policy=POLICY,
                                   embedding=None, physics=Physics(), record=True,
                                   engine=Engine(laps="off"))
    path = off_rec.trajectory[:, 0].double()
    n = int(off_rec.steps[0])
    assert n == 8640 and bool(off_rec.bumped[0])
    t = n // 2                                    # it comes back each lap, but not quite
    back = (path[t, :2] - path[t - 160, :2]).norm()
    assert laps.TOLERANCE < back < 3 * laps.TOLERANCE
    (off, _), (skip, stats) = both(arena, start, genome, ONE)
    assert stats.skipped == 0
    assert torch.equal(skip.reward, off.reward) and int(skip.steps[0]) == n


def _closed(poses, actions, fires=True, nearest=0.5, fire_margin=0.0):
    """Feed one robot's sensing steps to ``laps.closed``; the steps at which it closes."""
    lap = laps.make_laps(on=True, fire_margin=fire_margin, robots=1)
    robots = make_robots(pose=np.zeros((1, 3), np.float32), n_rects=1, n_sensors=N, dim=1)
    robots.readings[0] = 1.0
    robots.readings[0, 0] = nearest
    robots.fires[0] = fires
    out = []
    for k, (p, a) in enumerate(zip(poses, actions, strict=True)):
        robots.pose[0], robots.action[0] = p, a
        if laps.closed(0, lap, robots.pose, robots.fires, robots.readings[0], robots.action):
            out.append(k)
    return out


def _circle(n, turn=math.pi / 80, drift=0.0):
    """Poses of a circle of ``turn`` a step, shifted ``drift`` m in x each full turn."""
    h = np.arange(n) * turn
    r = 0.01 / turn
    return np.stack([2 + r * np.sin(h) + drift * h / (2 * math.pi),
                     2 - r * np.cos(h), np.mod(h + math.pi, 2 * math.pi) - math.pi], 1)


def test_closed_needs_a_return_at_one_action_all_the_way():
    poses = _circle(400)
    assert _closed(poses, [1.0] * 400) == [160, 320]        # back after 160 steps, again
    actions = [1.0] * 400
    actions[100] = 0.9                                        # one other step restarts the run
    assert _closed(poses, actions) == [261]
    assert _closed(_circle(400, drift=2 * laps.TOLERANCE), [1.0] * 400) == []   # a spiral
    assert _closed(_circle(400, drift=0.4 * laps.TOLERANCE), [1.0] * 400) == [160, 320]
    assert _closed(poses, [1.0] * 400, fires=False) == []
    assert _closed(poses, [1.0] * 400, nearest=0.995, fire_margin=0.01) == []   # at the edge
    assert _closed(poses, [0.5] * 400) == []                  # no turn: no lap
    still = np.repeat(poses[:1], 400, axis=0)                 # a pose that never moves
    assert _closed(still, [0.5] * 400) == []


@pytest.mark.parametrize("kind, extra", [("noise", {"sigma": 0.0}), ("dead", {"p": 0.0})])
def test_nothing_is_skipped_under_faults_or_while_recording(kind, extra):
    """Faults are drawn per step: even at level 0, where no reading changes, no lap is
    skipped (``faults=none`` is the only kind that skips)."""
    arena = Arena.load("empty")
    faults = Faults(kind, **extra)
    keys = torch.arange(5, dtype=torch.long)
    _, stats = run_episodes_fast(arena.starts, constant(1.0), ONE.repeat(5), arena=arena,
                                 n_sensors=N, policy=POLICY, embedding=None, physics=Physics(),
                                 faults=faults, fault_keys=keys, engine=Engine(laps="skip"))
    assert stats.skipped == 0
    ep, stats = run_episodes_fast(arena.starts, constant(1.0), ONE.repeat(5), arena=arena,
                                  n_sensors=N, policy=POLICY, embedding=None, physics=Physics(),
                                  record=True, engine=Engine(laps="skip"))
    assert stats.skipped == 0 and ep.trajectory.shape[0] == 10_001


def test_a_bad_laps_value_is_refused():
    arena = Arena.load("empty")
    with pytest.raises(ValueError, match="engine.laps = 'sometimes': expected one of skip, off"):
        run_episodes_fast(arena.starts, constant(1.0), ONE.repeat(5), arena=arena, n_sensors=N,
                          policy=POLICY, embedding=None, engine=Engine(laps="sometimes"))
    with pytest.raises(ValueError, match=r"lap_fire_margin = -1.*\[0, 1.5\)"):
        run_episodes_fast(arena.starts, constant(1.0), ONE.repeat(5), arena=arena, n_sensors=N,
                          policy=POLICY, embedding=None, engine=Engine(lap_fire_margin=-1))


# committed jobs of the grid and the generation to evaluate again (fitness.npy records it)
COMMITTED = [("two_obstacles", "IBP.6", 8), ("one_obstacle", "IBP.24", 12)]


def late_generation(arena: str, method: str, generation: int):
    """(condition, genomes [runs * popsize, n], fitness.npy) of a committed job, its runs
    replayed to just before ``generation`` (ask, tell the record: no simulation)."""
    from pathlib import Path

    from omegaconf import OmegaConf

    from embedrl.evolution.optimizers import make_optimizer
    from embedrl.evolution.rebuild import condition_of
    folder = Path(__file__).parents[1] / "results/paper" / arena / method / "seed0"
    condition = condition_of(folder)
    record = np.load(folder / "fitness.npy")
    cfg = condition.config
    optimizer = make_optimizer(OmegaConf.create(cfg["es"]))
    strategies = optimizer.start(condition.policy.n_params, cfg["seed"], record.shape[1])
    for fitness in record[:generation - 1]:
        strategies = optimizer.tell(strategies, optimizer.ask(strategies), fitness)
    genomes = optimizer.ask(strategies)
    return condition, torch.as_tensor(genomes.reshape(-1, genomes.shape[-1]),
                                      dtype=torch.float32), record


@pytest.mark.parametrize("arena, method, generation", COMMITTED)
def test_the_committed_records_bit_for_bit_with_laps_off_and_skipping_keeps_them(
        arena, method, generation):
    """The grid's fitness records were written before lap skipping: ``laps=off`` gives a
    late generation of them bit for bit; ``skip`` gives every outcome of that generation
    and its fitness (within 1e-6: the contract; in fact equal), skipping some of it.

    The records were made on other machines: exact is a cross-machine claim here, and it
    holds because the fitness is float32 scalar code in numba whose only reassociated sums
    (the search's distances) choose a pair that the exact certificate then checks; seen equal
    on an AVX-512 machine both pinned and unpinned, and the suite runs pinned (portable,
    its default), whose machine code is the same on every x86-64 CPU with AVX2."""
    condition, flat, record = late_generation(arena, method, generation)
    off = condition.evaluate(flat, engine=condition.engine.replace(laps="off"))
    skip = condition.evaluate(flat, engine=condition.engine.replace(laps="skip"))
    assert np.array_equal(off.fitness.numpy().reshape(record.shape[1:]), record[generation - 1])
    for name in ("steps", "reached", "bumped"):
        assert torch.equal(getattr(skip.episodes, name), getattr(off.episodes, name)), name
    assert float((skip.fitness - off.fitness).abs().max()) <= 1e-6
    assert skip.search.skipped > 0.2 * off.episodes.robot_steps


def test_evaluate_takes_the_engine_of_a_config():
    """A folder written before ``engine.laps`` existed skips (the default) and one that says
    ``off`` does not; both evaluate through ``Engine.from_config``."""
    assert Engine.from_config({"kind": "auto", "cached": 64}).laps == "skip"
    opts = Engine.from_config({"kind": "fast", "cached": 32, "laps": "off",
                               "lap_fire_margin": 0.2})
    assert opts == Engine(kind="fast", cached=32, laps="off", lap_fire_margin=0.2)
    arena = Arena.load("empty")
    genome = constant(1.0)
    on = evaluate(genome, arena=arena, sensors=N, embedding=None, policy=POLICY,
                  physics=Physics(), engine=Engine.from_config({}))
    off = evaluate(genome, arena=arena, sensors=N, embedding=None, policy=POLICY,
                   physics=Physics(), engine=opts)
    assert on.search.skipped > 0 and off.search.skipped == 0
    assert torch.equal(on.fitness, off.fitness)


def test_skipped_late_episodes_end_as_the_float64_reference_says():
    """A late generation of a committed job: the first episodes that lap skipping skips end
    as ``tests/reference.py`` (float64, no shared code) says, step for step."""
    condition, flat, _ = late_generation("two_obstacles", "IBP.6", 8)
    arena = condition.arena
    starts = arena.starts.repeat(flat.shape[0], 1)
    owner = torch.arange(starts.shape[0]) // 5
    ep, stats = run_episodes_fast(starts, flat, owner, arena=arena, n_sensors=N, policy=POLICY,
                                  embedding=None, physics=Physics(), engine=Engine(laps="skip"))
    assert len(stats.touched) >= 3
    rects = arena.rects.double().numpy().tolist()
    for b in stats.touched[:3]:
        steps, reward, reached, bump = reference.ibp_episode(
            rects, arena.goal_x, starts[b].tolist(), N, flat[b // 5].double().numpy())
        assert (int(ep.steps[b]), bool(ep.reached[b]), bool(ep.bumped[b])) == \
            (steps, reached, bump)
        assert math.isclose(float(ep.reward[b]), reward, abs_tol=1e-6)
