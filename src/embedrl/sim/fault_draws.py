"""The draws of sonar faults (``faults.py``), the same bits on torch tensors and in numba.

Every draw comes from a counter-based generator: a hash of (seed, run, generation, genome,
start) gives each episode a key, and a hash of (key, what is drawn, reading index, sensor)
gives a uniform number.  So the faults an episode sees depend on nothing but those indices:
not on the loop (reference or fast), the batch's layout, the device or the thread count.
The hash is 32-bit (murmur3's finaliser), written with int64 operations whose products stay
below 2**49, so the same functions run on torch tensors (the reference loop) and, compiled
by numba (``register_jitable``), on scalars (the fast loop): one source, the same bits.
"""

from __future__ import annotations

import math

import torch
from numba.extending import register_jitable

from embedrl import kernel_cache  # noqa: F401  (first: kernels cached by all their sources)
from embedrl.sim.faults import Faults

_M = 0xFFFFFFFF
# what a uniform number is drawn for (the hash's salt)
CHOOSE, STUCK, NOISE_R, NOISE_A, DROP, EVALUATE = 1, 2, 3, 4, 5, 6


@register_jitable
def _mul32(h, c):
    """h * c mod 2**32 for h in [0, 2**32) and a constant c, every product below 2**49."""
    return (h * (c & 0xFFFF) + (((h * (c >> 16)) & 0xFFFF) << 16)) & _M


@register_jitable
def _fmix32(h):
    """murmur3's 32-bit finaliser."""
    h = h ^ (h >> 16)
    h = _mul32(h, 0x85EBCA6B)
    h = h ^ (h >> 13)
    h = _mul32(h, 0xC2B2AE35)
    return h ^ (h >> 16)


@register_jitable
def mix(h, v):
    """The hash of h [0, 2**32) followed by v >= 0 (ints, or int64 tensors of them)."""
    return _fmix32(((h ^ _mul32(v & _M, 0x9E3779B1)) + 0x7F4A7C15) & _M)


@register_jitable
def episode_key(seed, run, generation, genome, start):
    """An episode's key: the hash of its indices (genome: within its run's population)."""
    return mix(mix(mix(mix(mix(0x2545F491, seed), run), generation), genome), start)


@register_jitable
def uniform(key, salt, index, sensor):
    """A uniform number in [0, 1), a multiple of 2**-24, for draw ``salt`` at reading
    ``index`` (exact in float32 and float64; torch gives it as float32: cast it to float64
    before comparing it with a probability)."""
    return (mix(mix(mix(key, salt), index), sensor) >> 8) * (2.0 ** -24)


def chosen(faults: Faults, keys: torch.Tensor, n_sensors: int) -> torch.Tensor:
    """[B, N] bool: the sonars that are dead or stuck for each episode's key [B]."""
    u = uniform(keys[:, None], CHOOSE, 0, torch.arange(n_sensors, device=keys.device)
                ).double()
    if faults.k is None:
        return u < faults.p
    # the k smallest draws, ties to the lower sensor (a stable sort)
    order = torch.sort(u, dim=1, stable=True).indices[:, :faults.k]
    mask = torch.zeros(u.shape, dtype=torch.bool, device=keys.device)
    return mask.scatter_(1, order, True)


def apply_faults(faults: Faults, readings: torch.Tensor, keys: torch.Tensor, index: int,
                 max_range: float) -> torch.Tensor:
    """The faulty readings [B, N] (metres, float32) at reading ``index`` of episodes
    whose keys are ``keys`` [B] (int64)."""
    if not faults.active:
        return readings
    B, N = readings.shape
    sensor = torch.arange(N, device=keys.device)
    key = keys[:, None]
    if faults.kind == "dead":
        return torch.where(chosen(faults, keys, N), max_range, readings)
    if faults.kind == "stuck":
        value = (uniform(key, STUCK, 0, sensor).double() * max_range).to(readings.dtype)
        return torch.where(chosen(faults, keys, N), value, readings)
    if faults.kind == "dropout":
        drop = uniform(key, DROP, index, sensor).double() < faults.p
        return torch.where(drop, max_range, readings)
    # noise: Box-Muller in float64 (the radius from a uniform in (0, 1])
    u_r = uniform(key, NOISE_R, index, sensor).double()
    u_a = uniform(key, NOISE_A, index, sensor).double()
    z = torch.sqrt(-2.0 * torch.log(u_r + 2.0 ** -24)) * torch.cos((2 * math.pi) * u_a)
    return (readings + (faults.sigma * z).to(readings.dtype)).clamp(0.0, max_range)
