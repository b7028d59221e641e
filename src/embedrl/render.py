"""Pictures of the world, of the embeddings, and of a run's best policy.

    python -m embedrl.render arena=collect                  # the arena, robots, sonar rays
    python -m embedrl.render arena=generated arena.seed=3   # a generated world
    python -m embedrl.render arena=generated count=12       # seeds 0..11 (from arena.seed)
    python -m embedrl.render embedding=isomap sensors=72 dim=2   # the fitted embedding
    python -m embedrl.render FOLDER                         # a run's best policy, its paths
    python -m embedrl.render FOLDER animate=true            # ... as a GIF of its episodes

Any override of the app's config is accepted; ``out=PATH`` names the file (default
``outputs/render/<what>.png``; for a run folder ``FOLDER/trajectories.png`` or
``FOLDER/best_policy.gif``).  A run folder (``outputs/...``, ``results/paper/...``) takes:
``animate=true``, ``fps=20`` (frames a second), ``stride=N`` (steps a frame; default the
longest episode in 150 frames), ``format=gif|mp4`` (mp4 needs ffmpeg), ``run=N`` (default
the run with the best fitness), ``dpi=80``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from embedrl.config import UserError, compose, integer_option, run_cli
from embedrl.evolution.spec import RunSpec

FOLDER_OPTIONS = {"animate": "true or false", "fps": "an integer >= 1",
                  "stride": "an integer >= 1 (steps a frame)", "format": "gif or mp4",
                  "run": "a run's number", "dpi": "an integer >= 20", "out": "a file"}


def main(argv: list[str]) -> None:
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)
        return
    if argv and "=" not in argv[0]:
        render_folder(Path(argv[0]), argv[1:])
        return
    out, count = None, None
    rest = []
    for a in argv:
        if a.startswith("out="):
            out = Path(a[4:])
        elif a.startswith("count="):
            count = a[6:]
        else:
            rest.append(a)
    cfg = compose(rest)
    RunSpec.from_config(cfg)            # every value checked
    # lazy: the drawings load matplotlib and torch; --help and a bad value's line come
    # without them
    from embedrl.report.draw import arena_figure, save
    from embedrl.sim import Arena

    if count is not None:
        path = _render_worlds(cfg, count, out)
    elif any(a.split("=")[0].lstrip("+") in ("embedding", "dim") for a in rest):
        # lazy: report.embedding_plot loads matplotlib, numba, scipy, torch; this module does not
        from embedrl.report.embedding_plot import render_embedding
        path = render_embedding(cfg, out)
    else:
        arena = Arena.from_config(cfg.arena)      # a bad arena: its ArenaError, a UserError
        path = out or Path("outputs/render") / f"arena_{arena.name}.png"
        save(arena_figure(arena, sensors=int(cfg.sensors)), path)
    print(f"wrote {path}")


def _render_worlds(cfg, count: str, out: Path | None) -> Path:
    """``count`` generated worlds from ``arena.seed`` on, in one gallery."""
    # lazy: as in main
    from embedrl.report.draw import save, worlds_figure
    from embedrl.sim import Arena
    if "obstacles" not in cfg.arena:
        raise UserError("count=N draws generated worlds: use it with arena=generated")
    if not count.isdigit() or not 1 <= int(count) <= 60:
        raise UserError(f"count = {count!r}: expected an integer from 1 to 60 (worlds drawn)")
    spec = OmegaConf.to_container(cfg.arena, resolve=True)
    keep = {k: v for k, v in spec.items()
            if k not in ("name", "folder", "seed", "per_generation")}
    first, last = int(spec["seed"]), int(spec["seed"]) + int(count) - 1
    arenas = [Arena.generate(seed, **keep) for seed in range(first, last + 1)]
    path = out or Path("outputs/render") / f"worlds_o{spec['obstacles']}_s{first}-{last}.png"
    save(worlds_figure(arenas, title=f"{len(arenas)} generated worlds, {spec['obstacles']} "
                       f"blocks, seeds {first} to {last}"), path)
    return path


def _folder_options(args: list[str]) -> dict[str, str]:
    options = {}
    for a in args:
        key, eq, value = a.partition("=")
        if not eq or key not in FOLDER_OPTIONS:
            raise UserError(f"{a!r}: a run folder takes " + ", ".join(
                f"{k}=<{v}>" for k, v in FOLDER_OPTIONS.items()))
        options[key] = value
    return options


def _integer(options: dict, key: str, default, low: int):
    return integer_option(options, key, default, low, expected=FOLDER_OPTIONS[key])


def render_folder(folder: Path, args: list[str]) -> Path:
    """The best policy of the run folder ``folder``: its paths, or (animate=true) a GIF."""
    # lazy: a run folder's rebuild loads torch; --help and a bad value's line come without it
    import torch

    from embedrl.evolution.rebuild import best_genomes, condition_of
    options = _folder_options(args)
    if not (folder / "config.yaml").is_file() or not (folder / "best_genomes.csv").is_file():
        raise UserError(f"{folder}: not a run folder (expected its config.yaml and "
                        "best_genomes.csv, as python -m embedrl writes them)")
    animate = options.get("animate", "false").lower()
    if animate not in ("true", "false"):
        raise UserError(f"animate = {options['animate']!r}: expected true or false")
    fmt = options.get("format", "gif").lower()
    if fmt not in ("gif", "mp4"):
        raise UserError(f"format = {options['format']!r}: expected gif or mp4")
    fps = _integer(options, "fps", 20, 1)
    stride = _integer(options, "stride", None, 1)
    dpi = _integer(options, "dpi", 80, 20)
    fitness, genomes = best_genomes(folder)
    run = _integer(options, "run", int(np.argmax(fitness)), 0)
    if run >= len(fitness):
        raise UserError(f"run = {run}: expected 0 to {len(fitness) - 1} ({folder} has "
                        f"{len(fitness)} runs)")
    condition = condition_of(folder)
    genome = torch.as_tensor(genomes[run], dtype=torch.float32)
    method = f"{folder.parent.name} in '{condition.arena.name}', run {run}"
    if animate == "true":
        # lazy: report.animate loads matplotlib, torch; this module does not
        from embedrl.report.animate import write_animation
        path = Path(options.get("out") or folder / f"best_policy.{fmt}")
        write_animation(condition, genome, path, method, fps=fps, stride=stride, dpi=dpi)
    else:
        # lazy: as in main
        from embedrl.report.draw import save
        from embedrl.report.run_plots import best_policy_figure
        ev = condition.evaluate(genome[None], record=True)
        path = Path(options.get("out") or folder / "trajectories.png")
        save(best_policy_figure(ev, condition.arena, condition.physics, condition.policy,
                                genome[None], method, run), path)
    print(f"wrote {path}")
    return path


if __name__ == "__main__":
    sys.exit(run_cli(main))
