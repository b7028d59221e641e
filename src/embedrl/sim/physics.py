"""The robot's and the sonars' constants, and the ``sim`` group (``Physics``): plain Python.

Kept apart from the tensors of ``world.py`` and ``sonar.py`` so that a command line is
checked (``evolution/validate.py``) before torch loads.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from embedrl.config import UserError

ROBOT_RADIUS = 0.3   # m
MAX_RANGE = 1.5      # m, from the body surface
N_SENSORS_FULL = 72  # the paper's ring


@dataclass(frozen=True)
class Physics:
    """Constants of the robot and the episode (SPEC; paper section V-A)."""

    radius: float = ROBOT_RADIUS     # m
    max_range: float = MAX_RANGE     # m, sonar range from the body surface
    dt: float = 0.05                 # s, 20 steps per second
    speed_free: float = 0.5          # m/s when no sensor fires
    speed_sensing: float = 0.2       # m/s when some sensor fires
    max_steps: int = 10_000          # 500 s

    def __post_init__(self):
        for name in ("radius", "max_range", "dt", "speed_free", "speed_sensing"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 < v < math.inf:
                raise UserError(f"sim.{name} = {v!r} must be a finite number > 0")
        v = self.max_steps
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise UserError(f"sim.max_steps = {v!r} must be an integer >= 1")


def check_sensors(n_sensors, full: int = N_SENSORS_FULL, full_name: str | None = None) -> None:
    """A UserError, one line naming the accepted counts, unless ``n_sensors`` divides ``full``
    (``full_name``: the key ``full`` came from, said in the message)."""
    if isinstance(n_sensors, bool) or not isinstance(n_sensors, numbers.Integral) \
            or n_sensors < 1 or full % n_sensors:
        of = f" = {full_name}" if full_name else ""
        raise UserError(f"sensors = {n_sensors!r}: expected a divisor of {full}{of} "
                        f"({', '.join(map(str, divisors(full)))})")


def divisors(n: int) -> list[int]:
    return [d for d in range(n, 0, -1) if n % d == 0]
