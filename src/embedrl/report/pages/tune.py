"""docs/tune: Optuna's study of Isomap.12.2 in ``two_obstacles`` (``trials.md``, written by
``python -m embedrl.report.study``) and its best setting evaluated afresh against the
defaults (``evaluation/against.csv``, its two tests one Holm family)."""

from __future__ import annotations

from pathlib import Path

import yaml

from embedrl.report.pages.page import (
    CURVES,
    ROOT,
    TRAJECTORIES,
    Figure,
    Page,
    Tables,
    Text,
    number,
    under,
)
from embedrl.report.pages.steps import Report


def trials(path: Path) -> list[dict]:
    """``trials.md``'s table (best first), each cell as ``number`` reads it, a column's
    dots made underscores (``es_sigma0``, as a template can name it), and ``value3``: the
    value to three decimals, at which trials tie."""
    lines = [line for line in path.read_text().splitlines() if line.startswith("|")]
    head = [cell.strip().replace(".", "_") for cell in lines[0].strip("|").split("|")]
    rows = [dict(zip(head, (number(c.strip()) for c in line.strip("|").split("|")),
                     strict=True)) for line in lines[2:]]
    for row in rows:
        row["value3"] = f"{row['value']:.3f}"
    return rows


def fields(folder: Path) -> dict:
    grid = Tables.read(folder.parent / "paper" / "rounds" / "100")   # the lag it asks about
    return {"trials": trials(folder / "trials.md"),
            "tables": Tables.read(folder / "evaluation", "against.csv"),
            "grid_tables": grid,
            "grid": grid.s("two_obstacles", "Isomap.12.2"),
            # the default the study moves away from: the config's own
            "default_sigma0": yaml.safe_load((ROOT / "conf/es/cma.yaml").read_text())["sigma0"]}


PAGE = Page(
    name="tune",
    folder="docs/tune",
    # trials.md and Optuna's figures come from the study's folder, which is not committed
    # (python -m embedrl.report.study multirun/tune --out docs/tune, after the study)
    builds=(Report(runs=("results/tune_eval",), embeddings=False,
                   against="Isomap.12.2 [default]", out="docs/tune/evaluation"),),
    texts=(Text("tune_lag.md.j2", "docs/tune/README.md",
                begin="<!-- the lag: rendered by python -m embedrl.report tune -->",
                end="<!-- end of the lag -->"),
           Text("tune_moves.md.j2", "docs/tune/README.md",
                begin="<!-- what tuning moves: rendered by python -m embedrl.report tune -->",
                end="<!-- end of what tuning moves -->"),),
    fields=fields,
    family="evaluation/against.csv's rank and log-rank tests, Holm-adjusted together",
    figures=(Figure("optimization_history.png", "the study's trials: objective against "
                    "trial"),
             Figure("param_importances.png", "the study's parameter importances"),
             Figure("slice.png", "the objective against each parameter, a point a trial"),
             *under("evaluation", CURVES, TRAJECTORIES)),
)
