"""docs/scale, its thesis at more redundancy: each reduction against the IBP over the same
sonars (``against.csv``) and the lead against the sonars (``lead.csv``), their tests one
Holm family (``python -m embedrl.report --against raw`` writes both)."""

from __future__ import annotations

from pathlib import Path

from embedrl.report.pages.page import (
    CURVES,
    TRAJECTORIES,
    Figure,
    Page,
    Tables,
    Text,
    one,
    read_rows,
)
from embedrl.report.pages.steps import Report


def fields(folder: Path) -> dict:
    tables = Tables.read(folder, "against.csv")
    lead = read_rows(folder / "lead.csv")
    raw = [tables.s("two_obstacles", m) for m in dict.fromkeys(r["right"] for r in lead)]
    costs = read_rows(folder / "scale.csv")

    def cost(axis, embedding, method, sensors, readings):
        """The bench's row (None where it was not run)."""
        found = [r for r in costs if (r["axis"], r["embedding"], r["method"] or "",
                                      r["sensors"]) == (axis, embedding, method, sensors)
                 and (readings is None or r["readings"] == readings)]
        return found[0] if found else None

    exponents = read_rows(folder / "scale_exponents.csv")

    def exponent(axis, embedding, method, what):
        """The fitted exponent of ``what`` (a translation's or a generation's: no method)."""
        return one(exponents, axis=axis, embedding=embedding, method=method or None, cost=what)

    return {"tables": tables, "lead": lead, "cost": cost, "exponent": exponent,
            "exponents": exponents,
            # how many times sooner a reduction reaches 5 of 5 than the IBP beside it
            "speedup": [r["right_ert"] / r["left_ert"] for r in tables.tested()],
            "ibp_overlap": max(s["boot_low"] for s in raw) <= min(s["boot_high"] for s in raw)}


PAGE = Page(
    name="scale",
    folder="docs/scale",
    builds=(Report(runs=("results/redundancy",), embeddings=False, against="raw",
                   out="docs/scale"),),
    texts=(Text("scale_cost.md.j2", "docs/scale/README.md",
                begin="<!-- how the cost grows: rendered by python -m embedrl.report scale -->",
                end="<!-- end of how the cost grows -->"),
           Text("scale_thesis.md.j2", "docs/scale/README.md",
                begin="<!-- the thesis at more redundancy: rendered by python -m "
                      "embedrl.report scale -->",
                end="<!-- end of the thesis at more redundancy -->"),),
    fields=fields,
    family="against.csv's rank and log-rank tests and lead.csv's changes, Holm-adjusted "
           "together",
    figures=(CURVES, TRAJECTORIES,
             Figure("scale.png", "the cost of a fit and a generation against sonars and "
                    "readings")),
)
