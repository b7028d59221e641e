"""The engine's settings: which loop runs a generation's episodes, and how the fast one
searches and skips.  One frozen ``Engine`` (like ``sim.Physics``) is built from a config's
``engine`` group, checked here and nowhere else, and travels as one argument.

Its defaults are ``conf/engine/default.yaml``'s, read from there (the one place a user
looks for them); a key an old folder's config lacks takes today's default.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cache

import yaml

from embedrl.config import UserError, check_integer
from embedrl.embedding.base import Embedding
from embedrl.embedding.identity import Identity
from embedrl.paths import conf_dir

KINDS = ("auto", "fast", "reference")
LAP_MODES = ("skip", "off")


@cache
def _defaults() -> dict:
    return yaml.safe_load((conf_dir() / "engine" / "default.yaml").read_text())


def _default(key: str):
    return dataclasses.field(default_factory=lambda: _defaults()[key])


@dataclass(frozen=True)
class Engine:
    """How a generation's episodes are run (``conf/engine/default.yaml`` says each key).

    kind : ``auto`` (fast where it applies, else reference), ``fast`` or ``reference``
    cached : int >= 2, the fast loop's K (training readings kept per robot)
    laps : ``skip`` or ``off``, the fast loop's lap skipping (``evolution/numba_backend/laps.py``)
    lap_fire_margin : float, metres inside the sonar range that every step of a skipped
        lap sees an obstacle (checked against that range, which the engine does not know,
        by ``fire_margin``)
    """

    kind: str = _default("kind")
    cached: int = _default("cached")
    laps: str = _default("laps")
    lap_fire_margin: float = _default("lap_fire_margin")

    def __post_init__(self):
        if self.kind not in KINDS:
            raise UserError(f"engine.kind = {self.kind!r}: expected one of {', '.join(KINDS)}")
        check_integer("engine.cached", self.cached, low=2)
        if self.laps not in LAP_MODES:
            raise UserError(f"engine.laps = {self.laps!r}: expected one of "
                            f"{', '.join(LAP_MODES)}")
        # lap_fire_margin is checked against the sonar range it lies inside: fire_margin

    @classmethod
    def from_config(cls, node) -> Engine:
        """The engine of a config's ``engine`` node (a DictConfig or a dict; keys it lacks
        take the defaults: a folder written before ``engine.laps`` existed skips laps, as
        today's default, and its fitness record says what its generations were)."""
        node = {} if node is None else node
        unknown = set(node) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise UserError(f"engine.{sorted(unknown)[0]}: not a key of the engine group; "
                            f"expected {', '.join(f.name for f in dataclasses.fields(cls))}")
        return cls(**{key: node[key] for key in node})

    def replace(self, **changes) -> Engine:
        """This engine with ``changes`` (checked again)."""
        return dataclasses.replace(self, **changes)

    def fire_margin(self, max_range: float) -> float:
        """``lap_fire_margin`` as a fraction of the sonar range ``max_range`` (m), as the
        fast loop's readings are scaled; a UserError unless it lies in [0, max_range)."""
        m = self.lap_fire_margin
        ok = isinstance(m, int | float) and not isinstance(m, bool) and 0 <= m < max_range
        if not ok:
            raise UserError(f"engine.lap_fire_margin = {m!r}: expected metres in "
                            f"[0, {max_range:g}) (inside the sonar range, sim.max_range)")
        return m / max_range


def reads_raw(embedding: Embedding | None) -> bool:
    """The policy reads the readings themselves (identity, or None: an allocation's raw
    readings): no translation, no search."""
    return embedding is None or isinstance(embedding, Identity)


def supports(embedding: Embedding | None, device) -> bool:
    """Whether the fast loop computes what ``embedding.transform`` would on ``device`` (a
    torch.device or its name: ``cpu``, ``cuda:0``); decided without torch or numba, so that
    the command line checks ``engine`` before either loads."""
    if str(device).split(":")[0] != "cpu":
        return False
    if reads_raw(embedding):
        return True
    return (type(embedding).transform is Embedding.transform
            and embedding.projection == "line" and embedding.neighbors == "exact")


def choose_loop(engine: Engine, embedding: Embedding | None, device) -> str:
    """``fast`` or ``reference``: what ``engine.kind`` means for ``embedding`` (None: the raw
    readings, as an ``Allocation`` policy takes them) on ``device``; a UserError where
    ``fast`` is asked for and cannot serve."""
    ok = supports(embedding, device)
    if engine.kind == "fast" and not ok and embedding is None:
        raise UserError(f"engine.kind = fast does not run on {device}; use "
                        "engine.kind=auto or reference")
    if engine.kind == "fast" and not ok:
        raise UserError(f"engine.kind = fast does not serve {type(embedding).__name__} "
                        f"(projection={embedding.projection}, "
                        f"neighbors={embedding.neighbors}) on {device}; use "
                        "engine.kind=auto or reference")
    return "fast" if engine.kind == "fast" or (engine.kind == "auto" and ok) else "reference"
