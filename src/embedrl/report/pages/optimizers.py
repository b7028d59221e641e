"""docs/optimizers: four inputs under six optimizers; each input against Isomap.72.2 under
the same optimizer and each optimizer against ``cma`` on the same input (``summary.csv``'s
two comparisons), the page's tests one Holm family (``holm.csv``)."""

from __future__ import annotations

from functools import partial
from pathlib import Path

from embedrl.report.findings import ALPHA
from embedrl.report.pages.page import Figure, Page, Text, count_of, jobs_from, read_rows
from embedrl.report.pages.steps import Holm, Study
from embedrl.report.select import Against

FOLDER = "docs/optimizers"
# each input against Isomap.72.2 under the same optimizer (summary.csv's *_isomap columns),
# each optimizer against cma on the same input (*_cma)
CONTRASTS = (Against("input", "Isomap.72.2"), Against("es", "cma"))
REFERENCE, BASELINE = CONTRASTS
FAMILY = tuple(f"{FOLDER}/summary.csv:p_rank_{a.short}" for a in CONTRASTS)
RAW = ("IBP.72", "IBP.24", "IBP.6")


def ppo_full(compare: Path) -> list[dict]:
    """docs/rl's PPO runs at all five goals, by arena: IBP.72's count, the most any input
    has, the inputs that have it (from ``compare.csv``, at PPO's whole budget)."""
    out = []
    at_budget = [r for r in read_rows(compare) if r["axis"] == "robot_steps"]
    for arena in dict.fromkeys(r["arena"] for r in at_budget):
        counts = {r["method"]: count_of(r["ppo_full"]) for r in at_budget if r["arena"] == arena}
        most = max(counts.values())
        out.append({"arena": arena, "raw": counts["IBP.72"], "most": most,
                    "runs": int(str(at_budget[0]["ppo_full"]).split("/")[1]),
                    "best": [m for m, n in counts.items() if n == most]})
    return out


def fields(folder: Path) -> dict:
    holm = read_rows(folder / "holm.csv")
    rows = read_rows(folder / "summary.csv")
    page = {(r["row"], r["column"]): r["p_holm_page"] for r in holm}
    for i, row in enumerate(rows, start=1):
        row["p_isomap"] = page.get((i, f"p_rank_{REFERENCE.short}"))
        row["p_cma"] = page.get((i, f"p_rank_{BASELINE.short}"))
    arenas = list(dict.fromkeys(r["arena"] for r in rows))
    optimizers = list(dict.fromkeys(r["es"] for r in rows))
    orders = {(a, es): [r["input"] for r in sorted(
        (r for r in rows if r["arena"] == a and r["es"] == es and r["input"] in RAW),
        key=lambda r: -r["final_mean"])] for a in arenas for es in optimizers}
    return {"rows": rows, "arenas": arenas, "optimizers": optimizers, "orders": orders,
            # the optimizers whose order of the raw inputs in one_obstacle is not cma's
            "differing_orders": [es for es in optimizers if orders[("one_obstacle", es)]
                                 != orders[("one_obstacle", BASELINE.value)]],
            "raw": [r for r in rows if r["input"] in RAW],
            "isomap": [r for r in rows if r["input"] == REFERENCE.value],
            "holm": holm, "shown": [r for r in holm if r["p_holm_page"] < ALPHA],
            "evaluations": sorted({r["evaluations"] for r in rows}),
            # python -m embedrl.bench optimizers --out docs/optimizers/bench.csv
            "bench": read_rows(folder / "bench.csv"),
            "jobs_of": partial(jobs_from, rows),
            "ppo_full": ppo_full(folder.parent / "rl" / "compare.csv"),
            # the raw-input rows where Isomap.72.2 is shown above, under each optimizer
            "shown_by_es": {es: sum(r["es"] == es and r["p_isomap"] < ALPHA
                                    and r[f"prob_improvement_{REFERENCE.short}"] < 0.5
                                    for r in rows if r["input"] in RAW) for es in optimizers}}


PAGE = Page(
    name="optimizers",
    folder=FOLDER,
    builds=(Study("embedrl.report.optimizers", ("results/optimizers", "results/paper"),
                  out=FOLDER, against=CONTRASTS),
            Holm(FAMILY, out=f"{FOLDER}/holm.csv")),
    texts=(Text("optimizers_readme.md.j2", f"{FOLDER}/README.md"),),
    fields=fields,
    family=f"summary.csv's rank tests against {' and against '.join(a.value for a in CONTRASTS)}"
           ", Holm-adjusted together (holm.csv)",
    figures=(Figure("curves_*.png", "each arena's learning curves, a panel an input, a line "
                    "an optimizer"),
             Figure("gap.png", "final fitness per optimizer, a point an input")),
)
