"""docs/optimizers: four inputs under six optimizers; each input against Isomap.72.2 under
the same optimizer and each optimizer against ``cma`` on the same input (``summary.csv``'s
two comparisons), the page's tests one Holm family (``holm.csv``)."""

from __future__ import annotations

from pathlib import Path

from embedrl.report.findings import ALPHA
from embedrl.report.pages.page import Page, Text, read_rows
from embedrl.report.pages.steps import Holm, Study

FOLDER = "docs/optimizers"
FAMILY = (f"{FOLDER}/summary.csv:p_rank_isomap", f"{FOLDER}/summary.csv:p_rank_cma")
RAW = ("IBP.72", "IBP.24", "IBP.6")


def fields(folder: Path) -> dict:
    holm = read_rows(folder / "holm.csv")
    rows = read_rows(folder / "summary.csv")
    page = {(r["row"], r["column"]): r["p_holm_page"] for r in holm}
    for i, row in enumerate(rows, start=1):
        row["p_isomap"] = page.get((i, "p_rank_isomap"))
        row["p_cma"] = page.get((i, "p_rank_cma"))
    arenas = list(dict.fromkeys(r["arena"] for r in rows))
    optimizers = list(dict.fromkeys(r["es"] for r in rows))
    orders = {(a, es): [r["input"] for r in sorted(
        (r for r in rows if r["arena"] == a and r["es"] == es and r["input"] in RAW),
        key=lambda r: -r["final_mean"])] for a in arenas for es in optimizers}
    return {"rows": rows, "arenas": arenas, "optimizers": optimizers, "orders": orders,
            # the optimizers whose order of the raw inputs in one_obstacle is not cma's
            "differing_orders": [es for es in optimizers if orders[("one_obstacle", es)]
                                 != orders[("one_obstacle", "cma")]],
            "raw": [r for r in rows if r["input"] in RAW],
            "isomap": [r for r in rows if r["input"] == "Isomap.72.2"],
            "holm": holm, "shown": [r for r in holm if r["p_holm_page"] < ALPHA],
            "evaluations": sorted({r["evaluations"] for r in rows}),
            # python -m embedrl.bench optimizers --out docs/optimizers/bench.csv
            "bench": read_rows(folder / "bench.csv")}


PAGE = Page(
    name="optimizers",
    folder=FOLDER,
    builds=(Study("embedrl.report.optimizers", ("results/optimizers", "results/paper"),
                  out=FOLDER),
            Holm(FAMILY, out=f"{FOLDER}/holm.csv")),
    texts=(Text("optimizers_readme.md.j2", f"{FOLDER}/README.md"),),
    fields=fields,
    family="summary.csv's rank tests against Isomap.72.2 and against cma, Holm-adjusted "
           "together (holm.csv)",
)
