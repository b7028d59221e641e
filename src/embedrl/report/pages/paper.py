"""docs/paper: the paper's grid at round 1,000 and its earlier rounds, the findings of
SPEC tested as contrasts (``report/findings.py``), rendered into ``findings.md`` and the
README's paragraph."""

from __future__ import annotations

from pathlib import Path

from embedrl.report.findings import MARGIN
from embedrl.report.pages.page import (
    CURVES,
    EMBEDDINGS,
    KM,
    PROFILES,
    TRAJECTORIES,
    Page,
    Tables,
    Text,
    under,
)
from embedrl.report.pages.steps import Report

ROUNDS = (100, 250, 500)          # the earlier rounds, each a folder rounds/N


def each(tables: Tables, dim: int) -> list[dict]:
    """The contrasts of single ``dim``-dim conditions against the same at 2 dims."""
    return [r for r in tables.contrasts if r["arena"] == "two_obstacles"
            and str(r["left"]).endswith(f".{dim}") and r["right"] is not None
            and str(r["right"]).endswith(".2")]


def fields(folder: Path) -> dict:
    final = Tables.read(folder)
    rounds = {n: Tables.read(folder / "rounds" / str(n)) for n in ROUNDS}
    return {"final": final, "rounds": rounds, "every_round": [*rounds.values(), final],
            "each": each}


PAGE = Page(
    name="paper",
    folder="docs/paper",
    builds=(*(Report(runs=("results/paper",), evals=n, out=f"docs/paper/rounds/{n}")
              for n in ROUNDS),
            Report(runs=("results/paper",), out="docs/paper")),
    texts=(Text("paper_findings.md.j2", "docs/paper/findings.md"),
           Text("paper_readme.md.j2", "README.md",
                begin="<!-- the paper's findings: rendered by python -m embedrl.report paper "
                      "-->",
                end="<!-- end of the paper's findings -->")),
    fields=fields,
    family=f"every rank, log-rank and non-inferiority test (margin {MARGIN}) of a round's "
           "contrasts.csv, Holm-adjusted together",
    figures=(CURVES, KM, PROFILES, EMBEDDINGS, TRAJECTORIES,
             *under("rounds/*", CURVES, KM, PROFILES)),
)
