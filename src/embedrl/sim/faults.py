"""Sonar faults: dead, stuck, noisy and dropped readings (config group ``faults``).

- ``dead``: each sonar is dead for the whole episode with probability ``p`` (or exactly
  ``k`` sonars are); a dead sonar hears no echo: it reads the range (1.5 m).
- ``stuck``: the same choice of sonars, each reading one value drawn uniformly in
  [0, range] for the whole episode.
- ``noise``: every reading gets Gaussian noise of ``sigma`` metres, clipped to [0, range].
- ``dropout``: each reading, each step, is lost (reads the range) with probability ``p``.

A reading of the range does not fire, so a dead or dropped sonar counts as silent in the
motion rule.  Faults act on the readings in metres, before the fires test and the policy.

The draws are in ``fault_draws.py`` (torch, the reference loop) and
``evolution/numba_backend/faults.py`` (numba, the fast loop); this module is the group's
values alone, plain Python, so that a command line is checked before either loads.
"""

from __future__ import annotations

from dataclasses import dataclass

from embedrl.config import UserError

KINDS = ("none", "dead", "stuck", "noise", "dropout")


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


def faults_of(cfg):
    """A config's ``faults`` group as ``Faults`` (none where the config has none); a bad
    value is a UserError naming it."""
    if "faults" not in cfg:
        return Faults()
    f = cfg["faults"]
    return Faults(str(f.get("kind", "none")), f.get("p", 0.0), f.get("k"), f.get("sigma", 0.0))
