"""docs/paper: the paper's grid at round 1,000 and its earlier rounds, the findings of
SPEC tested as contrasts (``report/findings.py``), rendered into ``findings.md`` and the
README's paragraph."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from embedrl.report.pages.page import Page, Text, read_rows, words

ROUNDS = (100, 250, 500)          # the earlier rounds, each a folder rounds/N
FINAL = 1000
# a verdict as a tally counts it ("3 hold, 1 in speed only")
TALLIED = {"holds": "hold", "holds in speed only": "in speed only", "not shown": "not shown",
           "reversed": "reversed", "reversed in speed": "reversed in speed"}


@dataclass(frozen=True)
class Round:
    """One round's ``contrasts.csv`` and ``summary.csv``, looked up as the text needs."""
    budget: int
    contrasts: tuple[dict, ...]
    summary: tuple[dict, ...]

    @classmethod
    def read(cls, budget: int, folder: Path) -> Round:
        return cls(budget, tuple(read_rows(folder / "contrasts.csv")),
                   tuple(read_rows(folder / "summary.csv")))

    def c(self, arena: str, left: str) -> dict:
        """The contrast of ``left`` in ``arena`` (one a left set and arena in the grid)."""
        (row,) = [r for r in self.contrasts if r["arena"] == arena and r["left"] == left]
        return row

    def s(self, arena: str, method: str) -> dict:
        (row,) = [r for r in self.summary if r["arena"] == arena and r["method"] == method]
        return row

    def each(self, dim: int) -> list[dict]:
        """The contrasts of single ``dim``-dim conditions against the same at 2 dims."""
        return [r for r in self.contrasts if r["arena"] == "two_obstacles"
                and str(r["left"]).endswith(f".{dim}") and r["right"] is not None
                and str(r["right"]).endswith(".2")]

    def tested(self) -> list[dict]:
        """The contrasts with two sets: each carries two tests of the page's family."""
        return [r for r in self.contrasts if r["right"] is not None]

    @property
    def tests(self) -> int:
        return sum((r["p_rank"] is not None) + (r["p_logrank"] is not None)
                   for r in self.tested())

    def evaluations(self) -> str:
        spent = [r["evaluations"] for r in self.summary]
        return f"{min(spent):,} to {max(spent):,}"

    def arena(self, arena: str) -> list[dict]:
        return [r for r in self.summary if r["arena"] == arena]


def tally(rows: list[dict]) -> str:
    """``6 in speed only, 1 not shown, 1 reversed``, in the order of ``TALLIED``."""
    counts = Counter(r["verdict"] for r in rows)
    return ", ".join(f"{counts[v]} {TALLIED[v]}" for v in TALLIED if counts[v])


def by_verdict(rows: list[dict]) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for r in rows:
        out.setdefault(r["verdict"], []).append(r)
    return out


def fields(folder: Path) -> dict:
    final = Round.read(FINAL, folder)
    rounds = {n: Round.read(n, folder / "rounds" / str(n)) for n in ROUNDS}
    return {"final": final, "rounds": rounds, "every_round": [*rounds.values(), final],
            "tally": tally, "by_verdict": by_verdict, "words": words}


PAGE = Page(
    name="paper",
    folder="docs/paper",
    builds=(*(("-m", "embedrl.report", "results/paper", "--evals", str(n), "--out",
                f"docs/paper/rounds/{n}") for n in ROUNDS),
            ("-m", "embedrl.report", "results/paper", "--out", "docs/paper")),
    texts=(Text("paper_findings.md.j2", "docs/paper/findings.md"),
           Text("paper_readme.md.j2", "README.md",
                begin="<!-- the paper's findings: rendered by python -m embedrl.report paper "
                      "-->",
                end="<!-- end of the paper's findings -->")),
    fields=fields,
    family="every rank test and log-rank test of a round's contrasts.csv, Holm-adjusted "
           "together",
)
