"""docs/generalization: the paper's grid and the generalization experiment in held-out
generated worlds, and the collection as a factor; every test of the page in one Holm
family (``holm.csv``, ``python -m embedrl.report.holm``), which its verdicts read."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from embedrl.names import MethodId
from embedrl.report.findings import ALPHA
from embedrl.report.pages.page import (
    CURVES,
    TRAJECTORIES,
    Figure,
    Page,
    Text,
    one,
    read_rows,
    with_page_p,
)
from embedrl.report.pages.steps import Copy, Evaluate, Holm, Report, Study, Transfer

FOLDER = "docs/generalization"
# the page's family: each file's raw p-values (FILE:COLUMN:KEYS, as report/holm.py reads)
FAMILY = (f"{FOLDER}/transfer_contrasts.csv", f"{FOLDER}/experiment_contrasts.csv",
          f"{FOLDER}/collections_means.csv:p_kruskal:arena,collection",
          f"{FOLDER}/collections_ranking.csv:p_friedman")


@dataclass(frozen=True)
class Held:
    """The page's tables, each row of a tested file with ``p_page``: its p-value after
    Holm over the page's family (holm.csv)."""
    transfer: list[dict]
    contrasts: list[dict]
    experiment: list[dict]
    experiment_contrasts: list[dict]

    def t(self, arena: str, method: str, rows: str = "transfer") -> dict:
        """The one row of ``method`` trained in ``arena`` of the table ``rows``."""
        return one(getattr(self, rows), arena=arena, method=method)

    def top(self, arena: str, count: int) -> list[dict]:
        """The ``count`` conditions of ``arena`` with the highest held-out means."""
        return sorted((r for r in self.transfer if r["arena"] == arena),
                      key=lambda r: -r["mean"])[:count]

    def rows(self) -> int:
        """The rows ``transfer_runs.csv`` holds of the grid: a run and a world each."""
        return sum(r["runs"] * r["worlds"] for r in self.transfer)

    def best_raw(self, arena: str) -> dict:
        return max((r for r in self.transfer if r["arena"] == arena
                    and r["method"].startswith("IBP.")), key=lambda r: r["mean"])


def _named(test: dict) -> str:
    """A test of holm.csv as the page names it (from its label's cells)."""
    cells = [c.strip() for c in test["label"].split("|")]
    if test["column"] == "p_kruskal":
        return f"{cells[1]}'s four reductions told apart"
    if test["column"] == "p_friedman":
        return "the collections' agreement on an order"
    arena, method, against = cells[:3]
    where = "on the worlds" if arena.startswith("generated") else f"in `{arena}`"
    source = "the grid" if test["file"].endswith("/transfer_contrasts.csv") else "the experiment"
    return f"{method} against {against} trained {where} ({source})"


def fields(folder: Path) -> dict:
    holm = read_rows(folder / "holm.csv")
    def tested(name: str) -> list[dict]:
        return with_page_p(read_rows(folder / name), holm, name)

    held = Held(read_rows(folder / "transfer.csv"), tested("transfer_contrasts.csv"),
                read_rows(folder / "experiment_transfer.csv"), tested("experiment_contrasts.csv"))
    means = read_rows(folder / "collections_means.csv")
    kruskal = {r["label"]: r["p_holm_page"] for r in holm if r["column"] == "p_kruskal"}
    collections = sorted({r["collection"] for r in means})
    by_collection = []
    for c in collections:
        these = sorted((r for r in means if r["collection"] == c), key=lambda r: -r["mean"])
        by_collection.append({"collection": c, "rows": these, "first": these[0]["method"],
                              "last": these[-1]["method"],
                              "order": [r["method"] for r in these],
                              "p_page": kruskal[f"arena {these[0]['arena']} | collection {c}"]})
    (ranking,) = read_rows(folder / "collections_ranking.csv")
    ranking["p_page"] = next(r["p_holm_page"] for r in holm if r["column"] == "p_friedman")
    kept = [r for r in held.transfer if r["mean"] > 0.5 * r["trained_mean"]]
    survive = [{**r, "text": _named(r)} for r in holm if r["p_holm_page"] < ALPHA]
    summary = read_rows(folder / "summary.csv")
    return {"held": held, "holm": holm, "kept_half": kept,
            # the experiment's conditions whose held-out mean is below their training's, a
            # world's share of it (on the worlds a training fitness sums the generation's)
            "held_less": [r for r in held.experiment
                          if r["mean"] < r["trained_mean"] / r["trained_worlds"]],
            "best_kept": max(held.transfer, key=lambda r: r["mean"] / r["trained_mean"]),
            "collections": read_rows(folder / "collections.csv"),
            "by_collection": by_collection, "ranking": ranking,
            "summary": summary,
            # the jobs whose embedding is fitted once (no +align: not refitted online)
            "fixed": [r for r in summary if not MethodId.parse(r["method"]).variants],
            "redraws": read_rows(folder / "redraws.csv"),
            "cost": read_rows(folder / "worlds_cost.csv"),
            "survive": survive}


PAGE = Page(
    name="generalization",
    folder=FOLDER,
    # the evaluations' rows are committed (transfer_runs.csv): a build evaluates only what
    # they lack, then the report makes the tables
    builds=(Evaluate("results/paper", ("worlds=generated", "worlds.count=100",
                                       "arenas=one_obstacle,two_obstacles")),
            Transfer("results/paper"),
            Evaluate("results/generalization", ("worlds=generated", "worlds.count=100")),
            Transfer("results/generalization", against="two_obstacles"),
            *(Copy(f"results/paper/{name}", f"{FOLDER}/{name}")
              for name in ("transfer.csv", "transfer_contrasts.csv", "transfer.md",
                           "transfer.png")),
            *(Copy(f"results/generalization/{name}", f"{FOLDER}/experiment_{new}")
              for name, new in (("transfer.csv", "transfer.csv"),
                                ("transfer_contrasts.csv", "contrasts.csv"),
                                ("transfer.md", "transfer.md"),
                                ("transfer.png", "transfer.png"))),
            Report(runs=("results/generalization",), embeddings=False, out=FOLDER),
            Study("embedrl.report.collections", ("results/collections", "results/paper"),
                  evals=250),
            Holm(FAMILY, out=f"{FOLDER}/holm.csv")),
    texts=(Text("generalization_readme.md.j2", f"{FOLDER}/README.md"),),
    fields=fields,
    family="holm.csv: the grid's transfer contrasts, the experiment's, the collections' "
           "Kruskal-Wallis tests and the Friedman test, Holm-adjusted together",
    figures=(CURVES, TRAJECTORIES,
             Figure("worlds.png", "the generated worlds"),
             Figure("transfer.png", "the paper's grid in held-out worlds"),
             Figure("experiment_transfer.png", "the experiment in held-out worlds")),
)
