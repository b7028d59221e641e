"""docs/future: the paper's two open questions run, evolved sensor allocation against
Isomap.72.2 (``allocation/``) and the embedding refitted online against its fitted-once
base (``online/``); each folder's ``against.csv`` one Holm family."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from embedrl.names import MethodId
from embedrl.report.pages.page import CURVES, ROOT, Page, Tables, Text, under
from embedrl.report.pages.steps import Report
from embedrl.runs import read_metrics

ARENAS = ("one_obstacle", "two_obstacles")
ONLINE_EVALS = 100       # the budget the online report cuts every run at


def generations_at(evals: int, runs: Path = ROOT / "results" / "online") -> list[int]:
    """The generations the refitted runs had run when they reached ``evals`` evaluations
    (the report's cut: the first generation at or past it), each count once."""
    found: set[int] = set()
    for path in sorted(runs.glob("*/*/seed*/metrics.csv")):
        for cols in read_metrics(path).values():
            reached = cols["evaluations"] >= evals
            if reached.any():                   # a run short of the cut is not counted
                found.add(int(cols["generation"][np.argmax(reached)]))
    return sorted(found)


def fields(folder: Path) -> dict:
    online = Tables.read(folder / "online", "against.csv")
    return {"alloc": Tables.read(folder / "allocation", "against.csv"), "online": online,
            "online_generations": generations_at(ONLINE_EVALS),
            "refitted_jobs": sum(bool(MethodId.parse(r["method"]).variants)
                                 for r in online.summary)}


PAGE = Page(
    name="future",
    folder="docs/future",
    # each experiment's runs beside the paper's at the same budget, against its baseline
    builds=(Report(runs=("results/allocation", "results/paper"), evals=250,
                   methods=("Alloc.3", "Alloc.4", "Alloc.6", "IBP.3", "IBP.4", "IBP.6",
                            "Isomap.72.2", "Isomap.24.2"),
                   arenas=ARENAS, against="Isomap.72.2", expect="below",
                   out="docs/future/allocation"),
            Report(runs=("results/online", "results/paper"),
                   methods=("Isomap.72.2", "Isomap.24.2", "Isomap.72.2+align",
                            "Isomap.72.2+raw", "Isomap.24.2+align", "Isomap.24.2+raw"),
                   arenas=ARENAS, against="base", out="docs/future/online",
                   evals=ONLINE_EVALS)),
    texts=(Text("future_readme.md.j2", "docs/future/README.md"),),
    fields=fields,
    family="each experiment's against.csv: its rank and log-rank tests, Holm-adjusted "
           "together",
    figures=(*under("online", CURVES), *under("allocation", CURVES)),
)
