"""An arena's YAML read and checked against SPEC's rules, in plain Python (no tensors: the
command line checks its arenas before torch loads); ``arena.py`` makes the tensors."""

from __future__ import annotations

import math
from pathlib import Path

import yaml

from embedrl.config import UserError
from embedrl.paths import conf_dir
from embedrl.sim.physics import ROBOT_RADIUS


class ArenaError(UserError):
    """An arena file that cannot be used; the message names the file and the problem."""


def arena_names() -> list[str]:
    """Arenas shipped in ``conf/arena/``."""
    return sorted(p.stem for p in (conf_dir() / "arena").glob("*.yaml"))


def read_arena_file(name_or_path: str | Path) -> tuple[Path, object]:
    """(the file, its YAML's data) of a name from ``conf/arena/`` or a path to a YAML file."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = conf_dir() / "arena" / f"{name_or_path}.yaml"
        if not path.is_file():
            raise ArenaError(f"unknown arena {str(name_or_path)!r}: expected one of "
                             f"{', '.join(arena_names())} or a path to a .yaml file")
    if not path.is_file():
        raise ArenaError(f"arena file {str(path)!r} does not exist")
    try:
        return path, yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ArenaError(f"arena file {path}: not valid YAML ({_yaml_problem(exc)})") \
            from None


def check_arena(data: object, source: str = "<dict>"
                ) -> tuple[str, list[list[float]], float, list[list[float]]]:
    """(name, rects, goal_x, starts) of an arena's mapping, every rule of SPEC checked; an
    ``ArenaError`` naming ``source`` and the problem otherwise."""
    def fail(msg: str) -> ArenaError:
        return ArenaError(f"arena {source}: {msg}")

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
    return str(data.get("name", Path(source).stem)), rects, goal_x, starts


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
