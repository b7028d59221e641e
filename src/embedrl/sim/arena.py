"""Arenas: axis-aligned rectangles, a goal line and five start poses, read from YAML."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import torch
import yaml

from embedrl.config import UserError
from embedrl.paths import conf_dir

ROBOT_RADIUS = 0.3


class ArenaError(UserError):
    """An arena file that cannot be used; the message names the file and the problem."""


@dataclass(frozen=True)
class Arena:
    """A 2D world of axis-aligned rectangles (metres).

    Attributes
    ----------
    name : str
    rects : torch.Tensor, float32 [R, 4]
        ``x_min, y_min, x_max, y_max`` of every obstacle, outer walls included.
    goal_x : float
        A robot whose centre reaches ``x <= goal_x`` has reached the goal.
    starts : torch.Tensor, float32 [S, 3]
        ``x, y, heading`` (radians) of the start poses (five in the task arenas).
    """

    name: str
    rects: torch.Tensor
    goal_x: float
    starts: torch.Tensor

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``x_min, y_min, x_max, y_max`` over every rectangle."""
        r = self.rects
        return (r[:, 0].min().item(), r[:, 1].min().item(),
                r[:, 2].max().item(), r[:, 3].max().item())

    @property
    def device(self) -> torch.device:
        return self.rects.device

    def to(self, device: torch.device | str) -> Arena:
        device = torch.device(device)
        if self.rects.device == device:
            return self
        return replace(self, rects=self.rects.to(device), starts=self.starts.to(device))

    @staticmethod
    def names() -> list[str]:
        """Arenas shipped in ``conf/arena/``."""
        return sorted(p.stem for p in (conf_dir() / "arena").glob("*.yaml"))

    @classmethod
    def load(cls, name_or_path: str | Path, device: torch.device | str = "cpu") -> Arena:
        """Read and validate an arena.

        Parameters
        ----------
        name_or_path : str or Path
            A name from ``conf/arena/`` (``"empty"``) or a path to a YAML file.
        """
        path = Path(name_or_path)
        if path.suffix not in (".yaml", ".yml"):
            path = conf_dir() / "arena" / f"{name_or_path}.yaml"
            if not path.is_file():
                raise ArenaError(f"unknown arena {str(name_or_path)!r}: expected one of "
                                 f"{', '.join(cls.names())} or a path to a .yaml file")
        if not path.is_file():
            raise ArenaError(f"arena file {str(path)!r} does not exist")
        try:
            data = yaml.safe_load(path.read_text())
        except yaml.YAMLError as exc:
            raise ArenaError(f"arena file {path}: not valid YAML ({_yaml_problem(exc)})") \
                from None
        if isinstance(data, dict) and "defaults" in data and path.parent == conf_dir() / "arena":
            # a config built on another (generated_k4): Hydra composes it
            from embedrl.config import compose
            return cls.from_config(compose([f"arena={path.stem}"]).arena, device)
        return cls.from_dict(data, source=str(path)).to(device)

    @classmethod
    def from_config(cls, node, device: torch.device | str = "cpu") -> Arena:
        """From the Hydra group ``arena`` (an OmegaConf node holding the YAML's keys)."""
        from omegaconf import OmegaConf
        data = OmegaConf.to_container(node, resolve=True) if OmegaConf.is_config(node) else node
        name = data.get("name", "?") if isinstance(data, dict) else "?"
        return cls.from_dict(data, source=f"'{name}'").to(device)

    @classmethod
    def generate(cls, seed: int = 0, *, obstacles: int = 2, device: torch.device | str = "cpu",
                 **spec) -> Arena:
        """A world drawn from ``seed`` (``sim/generate.py``): the paper's corridor with
        ``obstacles`` blocks, solvable from every start; ``spec``: the other keys of
        ``conf/arena/generated.yaml`` (frame, zone, block_width, ...)."""
        from embedrl.sim.generate import WorldSpec, generate
        world = generate(WorldSpec.from_dict({"seed": seed, "obstacles": obstacles, **spec}))
        return cls.from_dict(world.data, source=f"'{world.data['name']}'").to(device)

    @classmethod
    def from_dict(cls, data: object, source: str = "<dict>") -> Arena:
        """Build an arena from the YAML's mapping, checking every rule of SPEC (a mapping of
        ``seed`` and ``obstacles`` instead of ``rects``: a generated world)."""
        def fail(msg: str) -> ArenaError:
            return ArenaError(f"arena {source}: {msg}")

        if isinstance(data, dict) and "rects" not in data and "obstacles" in data:
            return cls.generate(**{k: v for k, v in data.items() if k not in ("name", "folder")})

        if not isinstance(data, dict):
            raise fail("expected a mapping with keys rects, goal_x, starts")
        for key in ("rects", "goal_x", "starts"):
            if key not in data:
                raise fail(f"missing key {key!r} (needed: rects, goal_x, starts)")
        rects = _float_rows(data["rects"], 4, "rects", "[x_min, y_min, x_max, y_max]", fail)
        starts = _float_rows(data["starts"], 3, "starts", "[x, y, heading]", fail)
        if not _is_number(data["goal_x"]):
            raise fail(f"goal_x must be a number, got {data['goal_x']!r}")
        goal_x = float(data["goal_x"])
        if not math.isfinite(goal_x):
            raise fail(f"goal_x = {goal_x}: must be finite")
        for i, (x0, y0, x1, y1) in enumerate(rects):
            if x0 > x1 or y0 > y1:
                raise fail(f"rects[{i}] = {[x0, y0, x1, y1]} has min > max "
                           "(expected x_min <= x_max and y_min <= y_max)")
        xmin = min(r[0] for r in rects)
        xmax = max(r[2] for r in rects)
        if not xmin < goal_x < xmax:
            raise fail(f"goal_x = {goal_x} lies outside the arena (x from {xmin} to {xmax})")
        for i, (x, y, _h) in enumerate(starts):
            for j, r in enumerate(rects):
                if _point_rect_distance(x, y, r) <= ROBOT_RADIUS:
                    raise fail(f"starts[{i}] = {starts[i]} is inside or touching rects[{j}] = "
                               f"{r} (the robot's centre must be more than {ROBOT_RADIUS} m "
                               "from every rectangle)")
            if x <= goal_x:
                raise fail(f"starts[{i}] = {starts[i]} is already at the goal (x <= {goal_x})")
        name = str(data.get("name", Path(source).stem))
        return cls(name=name, rects=torch.tensor(rects, dtype=torch.float32),
                   goal_x=goal_x, starts=torch.tensor(starts, dtype=torch.float32))


def _float_rows(value, width, key, shape, fail) -> list[list[float]]:
    if not isinstance(value, list) or not value:
        raise fail(f"{key} must be a non-empty list of {shape}")
    rows = []
    for i, row in enumerate(value):
        if not isinstance(row, list | tuple) or len(row) != width:
            raise fail(f"{key}[{i}] = {row!r}: expected {width} numbers {shape}")
        if not all(_is_number(v) for v in row):
            raise fail(f"{key}[{i}] = {row!r}: expected {width} numbers {shape}")
        rows.append([float(v) for v in row])
        if not all(math.isfinite(v) for v in rows[-1]):
            raise fail(f"{key}[{i}] = {row!r}: numbers must be finite")
    return rows


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """A YAML error in one line: where, and what."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc).strip().splitlines()[0]
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return f"{where}{problem}"


def _is_number(v) -> bool:
    """An int or a float (a YAML ``yes`` or ``"1.0"`` is no coordinate)."""
    return isinstance(v, int | float) and not isinstance(v, bool)


def _point_rect_distance(x: float, y: float, rect: list[float]) -> float:
    dx = max(rect[0] - x, 0.0, x - rect[2])
    dy = max(rect[1] - y, 0.0, y - rect[3])
    return math.hypot(dx, dy)
