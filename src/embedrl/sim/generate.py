"""Generated worlds (``arena=generated``): the paper's corridor with blocks drawn from a seed.

A world is the frame of ``conf/arena/generated.yaml`` (by default the paper's 12 x 4 m
corridor inside 0.2 m walls, its goal line x <= 1 and its five starts) and ``obstacles``
blocks, each on the lower wall, on the upper wall or standing free, of a width and a length
drawn from the YAML's ranges, anywhere in the zone between the goal and the starts.  The
draw uses ``numpy.random.default_rng(seed).random()`` alone (PCG64's doubles, the same on
every machine) and rounds every coordinate to a centimetre, so one seed gives one YAML.

Every world is solvable.  ``path_exists`` rasterises the centres a disc of the robot's
radius plus ``margin`` can take (a 2 cm grid; a centre is free where its distance to every
rectangle exceeds radius + margin), labels the free cells' 4-connected components
(``scipy.ndimage.label``) and asks that each start's cell share a component with a cell at
the goal.  Neighbouring free centres are 2 cm apart and the distance to the rectangles is
1-Lipschitz, so the disc passes the whole way with at least ``margin - 0.01`` to spare.  A
draw that fails, or that leaves a start within radius + margin of a block, is drawn again
from the same stream (``Generated.redraws`` counts them; docs/generalization/ gives the
share).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from embedrl.config import UserError
from embedrl.sim.physics import ROBOT_RADIUS

PAPER_STARTS = [[10.9037, 2.0, math.pi + d] for d in (0.0, 0.25, -0.25, 0.5, -0.5)]
GRID = 0.02            # m: the path check's cell
HELD_OUT = 2 ** 30     # world seeds from here on are never drawn for training
MAX_DRAWS = 1000       # draws of one seed before giving up (the YAML asks the impossible)


@dataclass(frozen=True)
class WorldSpec:
    """What ``conf/arena/generated.yaml`` holds: the frame and the ranges blocks are drawn
    from (metres).  ``zone`` [x_min, x_max]: where blocks may lie; ``block_width`` the
    x extent, ``block_length`` the y extent (a wall block reaches out from its wall);
    ``free_share`` the chance a block stands free instead of on a wall; ``margin`` the
    clearance beyond the robot's radius that the path check asks for; ``per_generation``
    k > 0: training runs in k worlds drawn afresh each generation (``training_seeds``)
    instead of in the seed's one world."""

    seed: int = 0
    obstacles: int = 2
    frame: tuple[float, float] = (12.0, 4.0)
    wall: float = 0.2
    goal_x: float = 1.0
    zone: tuple[float, float] = (2.5, 9.5)
    block_width: tuple[float, float] = (0.6, 1.2)
    block_length: tuple[float, float] = (1.0, 2.4)
    free_share: float = 0.4
    margin: float = 0.05
    radius: float = ROBOT_RADIUS
    per_generation: int = 0
    starts: list = field(default_factory=lambda: [list(s) for s in PAPER_STARTS])

    @classmethod
    def from_dict(cls, data: dict) -> WorldSpec:
        """From the YAML's mapping (``name`` ignored); every bad value is one ``UserError``."""
        known = set(cls.__dataclass_fields__) | {"name", "folder"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise UserError(f"arena=generated: unknown key(s) {', '.join(unknown)} (expected "
                            f"{', '.join(sorted(known - {'name', 'folder', 'radius'}))})")
        kw = {k: v for k, v in data.items() if k not in ("name", "folder")}
        for key in ("frame", "zone", "block_width", "block_length"):
            if key in kw:
                kw[key] = tuple(_numbers(kw[key], key, 2))
        spec = cls(**kw)
        spec.check()
        return spec

    def check(self) -> None:
        """Every value in its range, or a one-line ``UserError`` naming it."""
        def bad(key, value, expected):
            raise UserError(f"arena.{key} = {value!r}: expected {expected}")

        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            bad("seed", self.seed, "an integer >= 0")
        if isinstance(self.obstacles, bool) or not isinstance(self.obstacles, int) \
                or not 0 <= self.obstacles <= 12:
            bad("obstacles", self.obstacles, "an integer from 0 to 12")
        W, H = self.frame
        if not (W > 0 and H > 0):
            bad("frame", list(self.frame), "[width, height] > 0")
        if not 0 < self.goal_x < W:
            bad("goal_x", self.goal_x, f"a number in (0, {W})")
        lo, hi = self.zone
        if not self.goal_x <= lo < hi <= W:
            bad("zone", list(self.zone), f"[x_min, x_max] with {self.goal_x} <= x_min < x_max "
                f"<= {W}")
        for key in ("block_width", "block_length"):
            a, b = getattr(self, key)
            if not 0 < a <= b:
                bad(key, [a, b], "[min, max] with 0 < min <= max")
        if self.block_width[1] > hi - lo:
            bad("block_width", list(self.block_width), f"at most the zone's width {hi - lo}")
        if self.block_length[1] > H:
            bad("block_length", list(self.block_length), f"at most the frame's height {H}")
        if not 0 <= self.free_share <= 1:
            bad("free_share", self.free_share, "a probability in [0, 1]")
        if not 0 <= self.margin < 1:
            bad("margin", self.margin, "metres in [0, 1)")
        k = self.per_generation
        if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k <= 64:
            bad("per_generation", k, "an integer from 0 (the seed's one world) to 64")
        if self.wall <= 0:
            bad("wall", self.wall, "metres > 0")
        starts = _numbers(self.starts, "starts", None)
        if not starts:
            bad("starts", self.starts, "a list of [x, y, heading]")


@dataclass(frozen=True)
class Generated:
    """A drawn world: ``data`` the arena's YAML mapping (name, goal_x, rects, starts, and
    the spec that drew it), ``redraws`` the draws of this seed thrown away first."""

    data: dict
    redraws: int


def generate(spec: WorldSpec) -> Generated:
    """The world of ``spec.seed``: blocks drawn until every start has a path to the goal."""
    rng = np.random.default_rng(spec.seed)
    W, H = spec.frame
    w = spec.wall
    frame = [[-w, -w, W + w, 0.0], [-w, H, W + w, H + w], [-w, 0.0, 0.0, H], [W, 0.0, W + w, H]]
    for redraws in range(MAX_DRAWS):
        blocks = [_block(rng, spec) for _ in range(spec.obstacles)]
        rects = frame + blocks
        if _starts_clear(spec, rects) and path_exists(rects, spec.starts, spec.goal_x,
                                                      spec.radius + spec.margin):
            name = world_name(spec.obstacles, spec.seed, spec.per_generation)
            return Generated(data={"name": name, "goal_x": float(spec.goal_x), "rects": rects,
                                   "starts": [list(map(float, s)) for s in spec.starts]},
                             redraws=redraws)
    raise UserError(f"arena=generated seed {spec.seed}: no solvable world in {MAX_DRAWS} draws "
                    f"of {spec.obstacles} blocks (fewer obstacles, smaller blocks or a smaller "
                    "arena.margin would pass)")


def training_seeds(seed: int, generation: int, k: int) -> np.ndarray:
    """The k world seeds of a generation when training on a distribution of worlds: drawn
    from the stream of (``seed``, ``generation``), below ``HELD_OUT``; the same for every
    run and individual of that generation."""
    u = np.random.default_rng([seed, generation]).random(k)
    return np.floor(u * HELD_OUT).astype(np.int64)


def held_out_seeds(seed: int, count: int) -> np.ndarray:
    """Seeds of ``count`` worlds for evaluation only (``python -m embedrl.evaluate ...
    worlds=generated``): ``HELD_OUT + seed * 100,000 + i``, above every training seed."""
    if not 0 <= count <= 100_000:
        raise UserError(f"worlds.count = {count}: expected at most 100000")
    return HELD_OUT + seed * 100_000 + np.arange(count, dtype=np.int64)


def world_name(obstacles: int, seed: int, per_generation: int) -> str:
    """``generated-o2-s3`` (one world), ``generated-o2-s3-k4`` (4 worlds a generation)."""
    k = f"-k{per_generation}" if per_generation else ""
    return f"generated-o{obstacles}-s{seed}{k}"


def _block(rng: np.random.Generator, spec: WorldSpec) -> list[float]:
    """One block: where it stands, then its size and place (five doubles of the stream)."""
    W, H = spec.frame
    lo, hi = spec.zone
    kind, u_w, u_l, u_x, u_y = rng.random(5)
    width = _between(u_w, spec.block_width)
    length = _between(u_l, spec.block_length)
    x0 = _cm(lo + u_x * (hi - lo - width))
    x1 = _cm(x0 + width)
    if kind < spec.free_share:                       # free-standing
        y0 = _cm(u_y * (H - length))
        y1 = _cm(y0 + length)
    elif u_y < 0.5:                                  # on the lower wall
        y0, y1 = 0.0, _cm(length)
    else:                                            # on the upper wall
        y0, y1 = _cm(H - length), float(H)
    return [x0, y0, x1, y1]


def _between(u: float, span: tuple[float, float]) -> float:
    return span[0] + u * (span[1] - span[0])


def _cm(v: float) -> float:
    return round(float(v), 2)


def _distance(x: np.ndarray, y: np.ndarray, rect) -> np.ndarray:
    dx = np.maximum(np.maximum(rect[0] - x, x - rect[2]), 0.0)
    dy = np.maximum(np.maximum(rect[1] - y, y - rect[3]), 0.0)
    return np.hypot(dx, dy)


def _starts_clear(spec: WorldSpec, rects) -> bool:
    need = spec.radius + spec.margin
    return all(min(float(_distance(np.float64(x), np.float64(y), r)) for r in rects) > need
               for x, y, _ in spec.starts)


def path_exists(rects, starts, goal_x: float, clearance: float, grid: float = GRID) -> bool:
    """Whether a disc of radius ``clearance`` can go from every start (x, y, _) to x <=
    ``goal_x`` among ``rects``: the free centres of a ``grid``-metre raster, 4-connected."""
    # lazy: scipy, loaded only here
    from scipy import ndimage
    r = np.asarray(rects, np.float64)
    x0, y0, x1, y1 = r[:, 0].min(), r[:, 1].min(), r[:, 2].max(), r[:, 3].max()
    xs = np.arange(x0, x1 + grid / 2, grid)
    ys = np.arange(y0, y1 + grid / 2, grid)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    free = np.ones(X.shape, bool)
    for rect in r:
        free &= _distance(X, Y, rect) > clearance
    labels, _ = ndimage.label(free)                 # 4-connected (the default structure)
    goal = labels[xs <= goal_x]
    at_goal = set(np.unique(goal[goal > 0]).tolist())
    for sx, sy, _ in starts:
        i, j = int(round((sx - x0) / grid)), int(round((sy - y0) / grid))
        if not (0 <= i < len(xs) and 0 <= j < len(ys)) or labels[i, j] not in at_goal:
            return False
    return True


def _numbers(value, key: str, width: int | None) -> list:
    """value as a list of numbers (width given) or of [x, y, heading] rows (width None)."""
    def is_number(v):
        return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)

    if width is not None:
        if not isinstance(value, list | tuple) or len(value) != width \
                or not all(is_number(v) for v in value):
            raise UserError(f"arena.{key} = {value!r}: expected {width} numbers")
        return [float(v) for v in value]
    if not isinstance(value, list | tuple) or not all(
            isinstance(s, list | tuple) and len(s) == 3 and all(is_number(v) for v in s)
            for s in value):
        raise UserError(f"arena.{key} = {value!r}: expected a list of [x, y, heading]")
    return [list(map(float, s)) for s in value]
