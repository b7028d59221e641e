"""Arenas: axis-aligned rectangles, a goal line and five start poses, read from YAML."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import torch

from embedrl.config import compose, plain
from embedrl.paths import conf_dir
from embedrl.sim.arena_file import ArenaError, arena_names, check_arena, read_arena_file
from embedrl.sim.generate import WorldSpec, generate

__all__ = ["Arena", "ArenaError"]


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
        """This arena's tensors on ``device`` (itself where they are there)."""
        device = torch.device(device)
        if self.rects.device == device:
            return self
        return replace(self, rects=self.rects.to(device), starts=self.starts.to(device))

    @staticmethod
    def names() -> list[str]:
        """Arenas shipped in ``conf/arena/``."""
        return arena_names()

    @classmethod
    def load(cls, name_or_path: str | Path, device: torch.device | str = "cpu") -> Arena:
        """Read and validate an arena.

        Parameters
        ----------
        name_or_path : str or Path
            A name from ``conf/arena/`` (``"empty"``) or a path to a YAML file.
        """
        path, data = read_arena_file(name_or_path)
        if isinstance(data, dict) and "defaults" in data and path.parent == conf_dir() / "arena":
            # a config built on another (generated_k4): Hydra composes it
            return cls.from_config(compose([f"arena={path.stem}"]).arena, device)
        return cls.from_dict(data, source=str(path)).to(device)

    @classmethod
    def from_config(cls, node, device: torch.device | str = "cpu") -> Arena:
        """From the group ``arena``: a run spec's (the YAML's keys), or a composed config's."""
        data = plain(node)
        name = data.get("name", "?") if isinstance(data, dict) else "?"
        return cls.from_dict(data, source=f"'{name}'").to(device)

    @classmethod
    def generate(cls, seed: int = 0, *, obstacles: int = 2, device: torch.device | str = "cpu",
                 **spec) -> Arena:
        """A world drawn from ``seed`` (``sim/generate.py``): the paper's corridor with
        ``obstacles`` blocks, solvable from every start; ``spec``: the other keys of
        ``conf/arena/generated.yaml`` (frame, zone, block_width, ...)."""
        world = generate(WorldSpec.from_dict({"seed": seed, "obstacles": obstacles, **spec}))
        return cls.from_dict(world.data, source=f"'{world.data['name']}'").to(device)

    @classmethod
    def from_dict(cls, data: object, source: str = "<dict>") -> Arena:
        """Build an arena from the YAML's mapping, checking every rule of SPEC (a mapping of
        ``seed`` and ``obstacles`` instead of ``rects``: a generated world)."""
        if isinstance(data, dict) and "rects" not in data and "obstacles" in data:
            return cls.generate(**{k: v for k, v in data.items() if k not in ("name", "folder")})
        name, rects, goal_x, starts = check_arena(data, source)
        return cls(name=name, rects=torch.tensor(rects, dtype=torch.float32),
                   goal_x=goal_x, starts=torch.tensor(starts, dtype=torch.float32))
