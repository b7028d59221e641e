"""The fast loop's sonar faults: ``sim/fault_draws.py``'s draws, one reading at a time."""

from __future__ import annotations

import math

import numba
import numpy as np

from embedrl import kernel_cache  # noqa: F401  (first: kernels cached by all their sources)
from embedrl.sim.fault_draws import CHOOSE, DROP, NOISE_A, NOISE_R, STUCK, uniform


@numba.njit(cache=True)
def chosen_nb(kind, p, k, key, n_sensors, out):
    """``fault_draws.chosen`` for one episode into out [N] bool (k < 0: by probability p)."""
    if kind not in (1, 2):
        out[:] = False
        return
    u = np.empty(n_sensors)
    for s in range(n_sensors):
        u[s] = uniform(key, CHOOSE, 0, s)
    if k < 0:
        for s in range(n_sensors):
            out[s] = u[s] < p
        return
    order = np.argsort(u, kind="mergesort")            # stable: ties to the lower sensor
    out[:] = False
    for i in range(k):
        out[order[i]] = True


@numba.njit(cache=True, inline="always")
def fault_nb(kind, p, sigma, key, index, sensor, chosen, reading, max_range):
    """One reading (float32 metres) after the fault (``fault_draws.apply_faults``, the same
    draws)."""
    if kind == 1:
        return max_range if chosen else reading
    if kind == 2:
        if chosen:
            return np.float32(uniform(key, STUCK, 0, sensor) * np.float64(max_range))
        return reading
    if kind == 4:
        return max_range if uniform(key, DROP, index, sensor) < p else reading
    if kind == 3:
        radius = math.sqrt(-2.0 * math.log(uniform(key, NOISE_R, index, sensor)
                                           + 2.0 ** -24))
        z = radius * math.cos((2 * math.pi) * uniform(key, NOISE_A, index, sensor))
        value = reading + np.float32(sigma * z)
        return min(max(value, np.float32(0.0)), max_range)
    return reading
