"""Lap skipping (``engine.laps=skip``): a robot back at a pose it held a whole number of
steps ago, at one action all the way round, is moved through the rest of its episode
without sensing, and senses again only for its last lap.

Late in a run most robots circle until the 10,000-step time-out (92 to 96 % of a late
generation's robot-steps), and two in five of those circle at one constant action whose
lap is a whole number of steps: an active instance whose action is clipped to 0 or 1 turns
pi/80 a step, so the robot is back after exactly 160 steps (up to float32 rounding).  With
the action fixed the motion needs no sonar, no translation and no policy:
``fast_forward`` runs the moves, and every step's bump and goal tests, in the same
float32 operations as a normal step (tens of ns a step instead of a few us).  So wherever
the action would indeed have held, the episode is the unskipped one **bit for bit**: its
final pose is computed, not predicted from the lap.

When a lap closes, on a robot's run of sensing steps at one action (bit-equal), with the
pose that began the run kept (no history buffer):

1. every step of the run fired, its nearest reading at least ``fire_margin`` inside the
   range;
2. the pose is back within ``tol`` (metres, and radians of heading) of the run's first pose
   after P > 0 steps: the lap is a whole number of steps, and each later lap lands within
   rounding drift of the one just sensed;
3. at least two laps are left.

Then the robot is moved, unsensed, to P steps before its time-out, and its last lap is
stepped and sensed as usual.  The rounding drift (about 2e-6 rad of heading a lap) adds up
over the skipped laps, and now and then carries a lap onto another action's edge (measured
on the grid: one robot in some 1,600 changed its action after 50 laps): the last lap holds
the most drifted poses, so if any of its steps does not fire or acts otherwise, the robot
goes back to the step it skipped from and is simulated from there, sensing every step.

Why not skip circles whose lap is no whole number of steps (a constant turn that is not
the largest: a tenth of the time-outs): their later laps visit new poses between the lap's
samples, and a sliver of another action narrower than a step lies on some of those circles.
Measured on late generations of the grid, a rule that trusted one lap's samples there
(even with margins to the next instance between each two samples) changed 1 to 3 outcomes
in 1,200 episodes (docs/performance.md).

Step-keyed faults change the readings from step to step: with any ``faults`` other than
``none`` nothing is skipped; nor where poses are recorded (pictures, online refits).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

from embedrl import kernel_cache  # noqa: F401  (first: kernels cached by all their sources)
from embedrl.evolution.numba_backend.robot import REWOUND, SKIPPED, move_and_test

TOLERANCE = 1e-5          # m and rad: a pose "back" after a lap
NORMAL, VERIFYING, DONE = 0, 1, 2     # a robot's phase (DONE: rewound, never skips again)

Laps = namedtuple("Laps", "on fire_margin tol run_n run_action run_start phase saved_step "
                          "saved_pose")
Laps.__doc__ = """on (skipping enabled), fire_margin (in readings / range), tol; each
robot's run of sensing steps at one action: run_n [B] steps in it, run_action [B] f32,
run_start [B, 3] f32 the pose of its first step; its phase [B] (NORMAL, VERIFYING the last
lap after a skip, DONE), and the step and pose it skipped from (saved_step [B], saved_pose
[B, 3]), to go back to if the last lap disagrees."""


def make_laps(*, on: bool, fire_margin: float, robots: int, tol: float = TOLERANCE) -> Laps:
    """The bundle for ``robots`` robots (``fire_margin`` in metres over the range, as the
    readings are scaled; ``on`` False: nothing is skipped)."""
    B = robots
    return Laps(on=bool(on), fire_margin=np.float32(fire_margin), tol=float(tol),
                run_n=np.zeros(B, np.int64), run_action=np.zeros(B, np.float32),
                run_start=np.zeros((B, 3), np.float32), phase=np.zeros(B, np.int8),
                saved_step=np.zeros(B, np.int64), saved_pose=np.zeros((B, 3), np.float32))


@numba.njit(cache=True, inline="always")
def closed(b, lap, pose, fires, readings, action):
    """Add robot b's last sensing step (at pose[b], with fires[b], readings [N] / range and
    action[b]) to its run.  Returns the lap's length P in steps when the run has closed a
    lap under conditions 1-2 above (the action for the coming step is the run's), else 0."""
    run_n, run_start = lap.run_n, lap.run_start
    P = 0                                 # one exit: see kernels.py
    nearest = np.float32(1.0)
    if fires[b]:                          # (no sensor fires: nothing to look at)
        for k in range(readings.shape[0]):
            nearest = min(nearest, readings[k])
    a = action[b]
    if not fires[b] or nearest > np.float32(1.0) - lap.fire_margin:
        run_n[b] = 0                      # condition 1 fails: no run goes on
    elif run_n[b] == 0 or a != lap.run_action[b]:
        run_n[b] = 1                      # a run starts at this pose
        lap.run_action[b] = a
        run_start[b, 0], run_start[b, 1], run_start[b, 2] = pose[b, 0], pose[b, 1], pose[b, 2]
    else:
        run_n[b] += 1
        dh = abs(np.float64(pose[b, 2]) - np.float64(run_start[b, 2]))
        dh = min(dh, 2 * math.pi - dh)
        back = (dh < lap.tol
                and abs(np.float64(pose[b, 0]) - np.float64(run_start[b, 0])) < lap.tol
                and abs(np.float64(pose[b, 1]) - np.float64(run_start[b, 1])) < lap.tol)
        if back and a != np.float32(0.5):
            P = run_n[b] - 1
    return P


@numba.njit(cache=True, inline="always")
def fast_forward(world, pose, rect_dist, b, first, last, action):
    """Robot b's moves of steps first to last at ``action``, with no sensing; False if one
    of them bumps or reaches the goal (the caller then steps it as usual)."""
    for _ in range(first, last + 1):
        hit, goal = move_and_test(world, pose, b, action, True, rect_dist[b])
        if hit or goal:
            return False
    return True


@numba.njit(cache=True, inline="always")
def skip_or_rewind(b, t, ts, world, lap, robots):
    """The rule above for robot b before its move of step ts (the loop's step t plus its
    offset; robots: ``robot.Robots``).  In its last lap
    after a skip, a step that does not fire at the run's action sends it back to the step
    and pose it skipped from (rewound: sensed every step from there).  Otherwise, where
    ``closed`` finds a lap and two are left, it is moved to P steps before its time-out
    (or, should a move on the way bump or reach the goal, put back and never skipped
    again).  Returns (its step now, whether it was moved)."""
    pose, action, fires, counts, offset = (robots.pose, robots.action, robots.fires,
                                           robots.counts, robots.offset)
    saved_pose, last_step = lap.saved_pose, world.max_steps
    moved = False
    if lap.phase[b] == VERIFYING and not (fires[b] and action[b] == lap.run_action[b]):
        pose[b, 0], pose[b, 1], pose[b, 2] = saved_pose[b, 0], saved_pose[b, 1], saved_pose[b, 2]
        action[b], fires[b] = lap.run_action[b], True
        ts = lap.saved_step[b]
        offset[b] = ts - t
        counts[b, SKIPPED] = 0
        counts[b, REWOUND] += 1
        lap.phase[b] = DONE
    elif lap.phase[b] == NORMAL:
        P = closed(b, lap, pose, fires, robots.readings[b], action)
        if P > 0 and last_step - ts >= 2 * P:
            lap.saved_step[b] = ts
            saved_pose[b, 0], saved_pose[b, 1], saved_pose[b, 2] = pose[b, 0], pose[b, 1], \
                pose[b, 2]
            if fast_forward(world, pose, robots.rect_dist, b, ts, last_step - P, action[b]):
                counts[b, SKIPPED] += last_step - P - ts + 1
                ts = last_step - P                # its step now: it senses for the next
                offset[b] = ts - t
                lap.phase[b] = VERIFYING
                moved = True
            else:
                pose[b, 0], pose[b, 1], pose[b, 2] = saved_pose[b, 0], saved_pose[b, 1], \
                    saved_pose[b, 2]
                lap.phase[b] = DONE
    return ts, moved
