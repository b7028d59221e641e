"""Sonar faults: dead, stuck, noisy and dropped readings (config group ``faults``).

- ``dead``: each sonar is dead for the whole episode with probability ``p`` (or exactly
  ``k`` sonars are); a dead sonar hears no echo: it reads the range (1.5 m).
- ``stuck``: the same choice of sonars, each reading one value drawn uniformly in
  [0, range] for the whole episode.
- ``noise``: every reading gets Gaussian noise of ``sigma`` metres, clipped to [0, range].
- ``dropout``: each reading, each step, is lost (reads the range) with probability ``p``.

A reading of the range does not fire, so a dead or dropped sonar counts as silent in the
motion rule.  Faults act on the readings in metres, before the fires test and the policy.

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
from dataclasses import dataclass

import numba
import numpy as np
import torch
from numba.extending import register_jitable

from embedrl import kernel_cache  # noqa: F401  (first: kernels cached by all their sources)
from embedrl.config import UserError

KINDS = ("none", "dead", "stuck", "noise", "dropout")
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


@dataclass(frozen=True)
class Faults:
    """One fault model (see the module's docstring); ``kind`` none is the paper."""

    kind: str = "none"
    p: float = 0.0
    k: int | None = None
    sigma: float = 0.0

    def __post_init__(self):
        if self.kind not in KINDS:
            raise UserError(f"faults.kind = {self.kind!r}: expected one of {', '.join(KINDS)}")
        if isinstance(self.p, bool) or not isinstance(self.p, int | float) \
                or not 0 <= self.p <= 1:
            raise UserError(f"faults.p = {self.p!r}: expected a probability in [0, 1]")
        if self.k is not None and (isinstance(self.k, bool) or not isinstance(self.k, int)
                                   or self.k < 0):
            raise UserError(f"faults.k = {self.k!r}: expected null (use faults.p) or an "
                             "integer >= 0 (sonars chosen at random)")
        if isinstance(self.sigma, bool) or not isinstance(self.sigma, int | float) \
                or not 0 <= self.sigma < float("inf"):
            raise UserError(f"faults.sigma = {self.sigma!r}: expected a finite number >= 0 "
                             "(metres)")

    def check_sensors(self, n_sensors: int) -> None:
        if self.k is not None and self.kind in ("dead", "stuck") and self.k > n_sensors:
            raise UserError(f"faults.k = {self.k}: more than the {n_sensors} sonars")

    @property
    def active(self) -> bool:
        return self.kind != "none"

    @property
    def code(self) -> int:
        return KINDS.index(self.kind)

    def legend(self) -> str:
        """The method's legend suffix when evolved so: +noise0.05, +dead0.1, +deadk3."""
        if not self.active:
            return ""
        if self.kind == "noise":
            return f"+noise{self.sigma:g}"
        if self.kind in ("dead", "stuck") and self.k is not None:
            return f"+{self.kind}k{self.k}"
        return f"+{self.kind}{self.p:g}"

    # -- the reference loop: torch, a batch at a time ---------------------------------------
    def chosen(self, keys: torch.Tensor, n_sensors: int) -> torch.Tensor:
        """[B, N] bool: the sonars that are dead or stuck for each episode's key [B]."""
        u = uniform(keys[:, None], CHOOSE, 0, torch.arange(n_sensors, device=keys.device)
                    ).double()
        if self.k is None:
            return u < self.p
        # the k smallest draws, ties to the lower sensor (a stable sort)
        order = torch.sort(u, dim=1, stable=True).indices[:, :self.k]
        mask = torch.zeros(u.shape, dtype=torch.bool, device=keys.device)
        return mask.scatter_(1, order, True)

    def apply(self, readings: torch.Tensor, keys: torch.Tensor, index: int,
              max_range: float) -> torch.Tensor:
        """The faulty readings [B, N] (metres, float32) at reading ``index`` of episodes
        whose keys are ``keys`` [B] (int64)."""
        if not self.active:
            return readings
        B, N = readings.shape
        sensor = torch.arange(N, device=keys.device)
        key = keys[:, None]
        if self.kind == "dead":
            return torch.where(self.chosen(keys, N), max_range, readings)
        if self.kind == "stuck":
            value = (uniform(key, STUCK, 0, sensor).double() * max_range).to(readings.dtype)
            return torch.where(self.chosen(keys, N), value, readings)
        if self.kind == "dropout":
            drop = uniform(key, DROP, index, sensor).double() < self.p
            return torch.where(drop, max_range, readings)
        # noise: Box-Muller in float64 (the radius from a uniform in (0, 1])
        u_r = uniform(key, NOISE_R, index, sensor).double()
        u_a = uniform(key, NOISE_A, index, sensor).double()
        z = torch.sqrt(-2.0 * torch.log(u_r + 2.0 ** -24)) * torch.cos((2 * math.pi) * u_a)
        return (readings + (self.sigma * z).to(readings.dtype)).clamp(0.0, max_range)


# -- the fast loop: numba, one reading at a time ------------------------------------------------
@numba.njit(cache=True)
def chosen_nb(kind, p, k, key, n_sensors, out):
    """``Faults.chosen`` for one episode into out [N] bool (k < 0: by probability p)."""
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
    """One reading (float32 metres) after the fault (``Faults.apply``, the same draws)."""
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


def faults_of(cfg):
    """A config's ``faults`` group as ``Faults`` (none where the config has none); a bad
    value is a UserError naming it."""
    if "faults" not in cfg:
        return Faults()
    f = cfg.faults
    return Faults(str(f.get("kind", "none")), f.get("p", 0.0), f.get("k"), f.get("sigma", 0.0))
