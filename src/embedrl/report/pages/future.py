"""docs/future: the paper's two open questions run, evolved sensor allocation against
Isomap.72.2 (``allocation/``) and the embedding refitted online against its fitted-once
base (``online/``); each folder's ``against.csv`` one Holm family."""

from __future__ import annotations

from pathlib import Path

from embedrl.report.pages.page import CURVES, Page, Tables, Text, under
from embedrl.report.pages.steps import Report

ARENAS = ("one_obstacle", "two_obstacles")


def fields(folder: Path) -> dict:
    return {"alloc": Tables.read(folder / "allocation", "against.csv"),
            "online": Tables.read(folder / "online", "against.csv")}


PAGE = Page(
    name="future",
    folder="docs/future",
    # each experiment's runs beside the paper's at the same budget, against its baseline
    builds=(Report(runs=("results/allocation", "results/paper"), evals=250,
                   methods=("Alloc.3", "Alloc.4", "Alloc.6", "IBP.3", "IBP.4", "IBP.6",
                            "Isomap.72.2", "Isomap.24.2"),
                   arenas=ARENAS, against="Isomap.72.2", expect="below",
                   out="docs/future/allocation"),
            Report(runs=("results/online", "results/paper"), evals=100,
                   methods=("Isomap.72.2", "Isomap.24.2", "Isomap.72.2+align",
                            "Isomap.72.2+raw", "Isomap.24.2+align", "Isomap.24.2+raw"),
                   arenas=ARENAS, against="base", out="docs/future/online")),
    texts=(Text("future_readme.md.j2", "docs/future/README.md"),),
    fields=fields,
    family="each experiment's against.csv: its rank and log-rank tests, Holm-adjusted "
           "together",
    figures=(*under("online", CURVES), *under("allocation", CURVES)),
)
