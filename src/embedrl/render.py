"""Pictures of the world and of the embeddings.

    python -m embedrl.render arena=collect                  # the arena, robots, sonar rays
    python -m embedrl.render embedding=isomap sensors=72 dim=2   # the fitted embedding

Any override of the app's config is accepted; ``out=PATH`` names the PNG
(default ``outputs/render/<what>.png``).
"""

from __future__ import annotations

import sys
from pathlib import Path

from embedrl.config import UserError, compose, run_cli
from embedrl.evolution.validate import validate


def main(argv: list[str]) -> None:
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)
        return
    out = None
    rest = []
    for a in argv:
        if a.startswith("out="):
            out = Path(a[4:])
        else:
            rest.append(a)
    cfg = compose(rest)
    validate(cfg)
    from embedrl.report.draw import arena_figure, save
    from embedrl.sim import Arena

    if any(a.split("=")[0].lstrip("+") in ("embedding", "dim") for a in rest):
        from embedrl.report.embedding_plot import render_embedding
        path = render_embedding(cfg, out)
    else:
        try:
            arena = Arena.from_config(cfg.arena)
        except ValueError as exc:
            raise UserError(str(exc)) from None
        path = out or Path("outputs/render") / f"arena_{arena.name}.png"
        save(arena_figure(arena, sensors=int(cfg.sensors)), path)
    print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(run_cli(main))
