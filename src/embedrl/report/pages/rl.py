"""docs/rl: PPO (torchrl's and SB3's) beside CMA-ES; PPO with each input against PPO over
the raw sonars (``reductions.csv``) and the libraries and learners against each other
(``libraries_contrasts.csv``), the page's tests one Holm family (``holm.csv``)."""

from __future__ import annotations

from math import comb
from pathlib import Path

import yaml

from embedrl.config import UserError
from embedrl.report.findings import ALPHA
from embedrl.report.pages.page import ROOT, Figure, Page, Text, one, read_rows, with_page_p
from embedrl.report.pages.steps import Holm, Study
from embedrl.report.select import Against
from embedrl.runs import read_metrics

FOLDER = "docs/rl"
FAMILY = (f"{FOLDER}/reductions.csv", f"{FOLDER}/libraries_contrasts.csv")


def ran(runs: Path = ROOT / "results" / "rl") -> dict[str, dict]:
    """The ``rl`` group each library's runs were trained with (their config.yaml: what
    ran, not today's defaults), the one setting all of that library's jobs share."""
    found: dict[str, dict] = {}
    for path in sorted(runs.glob("*/*/seed*/config.yaml")):
        node = dict(yaml.safe_load(path.read_text())["rl"])
        library = node.pop("library", "torchrl")
        node.pop("name", None)
        if found.setdefault(library, node) != node:
            raise UserError(f"{path}: its rl group differs from the other {library} jobs': "
                            "the page states one setting a library")
    return found


def outcomes(runs: Path = ROOT / "results" / "rl") -> dict:
    """torchrl's PPO runs (``PPO.*`` jobs) by the most goals each reached: ``full`` (5),
    ``none`` (0) and ``between``, each with the span of their final best so far."""
    ends: dict[str, list[float]] = {"full": [], "none": [], "between": []}
    goals_between: list[int] = []
    for path in sorted(runs.glob("*/PPO.*/seed*/metrics.csv")):
        for cols in read_metrics(path).values():
            goals = int(cols["successes"].max())
            kind = "full" if goals == 5 else "none" if goals == 0 else "between"
            ends[kind].append(float(cols["best_so_far"][-1]))
            if kind == "between":
                goals_between.append(goals)
    return {"runs": sum(map(len, ends.values())), "goals_between": sorted(goals_between),
            **{kind: (len(v), min(v, default=None), max(v, default=None))
               for kind, v in ends.items()}}


def fields(folder: Path) -> dict:
    holm = read_rows(folder / "holm.csv")
    compare = read_rows(folder / "compare.csv")
    libraries = read_rows(folder / "libraries.csv")
    contrasts = with_page_p(read_rows(folder / "libraries_contrasts.csv"), holm,
                        "libraries_contrasts.csv")
    ppo_runs = int(str(compare[0]["ppo_runs"]).split("/")[1])
    settings = ran()
    return {"ppo": settings["torchrl"], "sb3": settings["sb3"], "outcomes": outcomes(),
            "reductions": with_page_p(read_rows(folder / "reductions.csv"), holm, "reductions.csv"),
            "contrasts": contrasts, "holm": holm, "ppo_runs": ppo_runs,
            # the smallest two-sided p of a rank test of n runs against n, no ties: 2 / C(2n, n)
            "least_p": 2 / comb(2 * ppo_runs, ppo_runs),
            # and the least of the file's such tests, where ties let it go lower
            "tied_least": min(r["p_rank"] for r in contrasts
                              if r["runs"] == r["against_runs"] == ppo_runs),
            "cmp": lambda arena, method, axis: one(compare, arena=arena, method=method,
                                                     axis=axis),
            "lib": lambda arena, method, learner, axis: one(
                libraries, arena=arena, method=method, learner=learner, axis=axis),
            "versus": lambda learner, against: [r for r in contrasts if r["learner"] == learner
                                                and r["against"] == against],
            "episodes": [r["budget"] for r in compare if r["axis"] == "episodes"],
            "shown": [r for r in holm if r["p_holm_page"] < ALPHA]}


PAGE = Page(
    name="rl",
    folder=FOLDER,
    builds=(Study("embedrl.report.compare", ("results/rl", "results/paper"), out=FOLDER,
                  # PPO with each input against PPO with the raw sonars (reductions.csv)
                  against=(Against("input", "raw"),)),
            Study("embedrl.report.libraries", ("results/rl", "results/paper"), out=FOLDER,
                  # SB3's PPO against torchrl's at equal frames, each PPO against CMA-ES at
                  # equal episodes (libraries_contrasts.csv)
                  against=(Against("learner", "PPO"), Against("learner", "CMA-ES"))),
            Holm(FAMILY, out=f"{FOLDER}/holm.csv")),
    texts=(Text("rl_readme.md.j2", f"{FOLDER}/README.md"),),
    fields=fields,
    family="reductions.csv's and libraries_contrasts.csv's rank tests, Holm-adjusted "
           "together (holm.csv)",
    figures=(Figure("compare_*.png", "CMA-ES against PPO in each arena, a column an input: "
                    "best so far against episodes and robot-steps"),
             Figure("libraries_*.png", "torchrl's PPO against SB3's in each arena")),
)
