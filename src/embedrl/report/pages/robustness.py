"""docs/robustness: the grid's best genomes under dead, noisy and dropped-out sonars
(``grid_<kind>_summary.csv``, described, not tested) and the methods evolved under noise
against their clean twins (``evolved_under_noise_contrasts.csv``: the page's one family of
tests, Holm over its rows)."""

from __future__ import annotations

from pathlib import Path

from embedrl.report.findings import ALPHA
from embedrl.report.pages.page import Figure, Page, Text, one, read_rows
from embedrl.report.pages.steps import Robustness
from embedrl.report.select import Against

FOLDER = "docs/robustness"
# the rows of the dead-sonar table: the grid's methods the page discusses
SHOWN = {"one_obstacle": ("Isomap.72.2", "Isomap.24.2", "KernelPCA.72.2", "Isomap.12.2",
                          "Isomap.6.2", "IBP.6", "IBP.72"),
         "two_obstacles": ("Isomap.72.2", "Isomap.24.2", "KernelPCA.72.2", "KernelPCA.6.2",
                           "Isomap.6.2", "IBP.6", "IBP.72")}
# the variants evolved under noise against their base, at each level
AGAINST_BASE = (Against("method", "base"),)


class Grid:
    """The grid's summaries under each kind of fault, looked up by arena, method, level."""

    def __init__(self, folder: Path):
        self.rows = {kind: read_rows(folder / f"grid_{kind}_summary.csv")
                     for kind in ("dead", "noise", "dropout")}

    def at(self, kind: str, arena: str, method: str, level: float) -> dict:
        return one(self.rows[kind], arena=arena, method=method, level=level)

    def half(self, kind: str, arena: str, method: str):
        """The level at which the method's mean falls to half (None: not within the sweep)."""
        return self.at(kind, arena, method, 0.0)["half_at"]

    def methods(self, kind: str, arena: str) -> list[str]:
        return list(dict.fromkeys(r["method"] for r in self.rows[kind] if r["arena"] == arena))

    def top(self, kind: str) -> float:
        return max(r["level"] for r in self.rows[kind])


def fields(folder: Path) -> dict:
    grid = Grid(folder)
    arenas = list(SHOWN)
    never = {a: [m for m in grid.methods("dead", a) if grid.half("dead", a, m) is None]
             for a in arenas}
    contrasts = read_rows(folder / "evolved_under_noise_contrasts.csv")
    top = grid.top("dead")
    kept = {a: {s: grid.at("dead", a, f"Isomap.{s}.2", top)["kept"] for s in (6, 12, 24, 72)}
            for a in arenas}
    return {"grid": grid, "shown": SHOWN, "arenas": arenas, "never": never,
            "both": [m for m in never[arenas[0]] if m in never[arenas[1]]],
            "methods": len(set(grid.methods("dead", arenas[0])) | set(grid.methods("dead",
                                                                                 arenas[1]))),
            "contrasts": contrasts,
            "isomap_72_keeps_most": all(max(k, key=k.get) == 72 for k in kept.values()),
            "held": [r for r in contrasts if r["p_holm"] < ALPHA],
            # the budgets of the runs whose best genomes the grid's tables evaluate
            "round_evals": sorted({r["evaluations"] for r in read_rows(
                folder.parent / "paper" / "rounds" / "100" / "summary.csv")
                if r["arena"] in SHOWN})}


PAGE = Page(
    name="robustness",
    folder=FOLDER,
    builds=(Robustness(f"{FOLDER}/grid_robustness.csv", out=FOLDER, stem="grid",
                       against=AGAINST_BASE),
            Robustness(f"{FOLDER}/evolved_under_noise.csv", out=FOLDER,
                       stem="evolved_under_noise", against=AGAINST_BASE)),
    texts=(Text("robustness_readme.md.j2", f"{FOLDER}/README.md"),),
    fields=fields,
    family="evolved_under_noise_contrasts.csv's rank tests, Holm over the file (the grid's "
           "tables are described, not tested)",
    figures=(Figure("grid_*.png", "the best genomes of the paper's grid under each fault: "
                    "mean fitness against the fault's level"),
             Figure("evolved_under_noise.png", "runs evolved under noise, tested with dead "
                    "sonars")),
)
