"""``python -m embedrl.report.libraries results/rl results/paper --out docs/rl``: two PPO
implementations beside CMA-ES on the same inputs: torchrl's (``python -m embedrl.rl``,
methods ``PPO.<method>``) and Stable-Baselines3's (``rl=sb3``, methods ``SB3PPO.<method>``),
with the same hyper-parameters and budget, against the evolution runs of ``<method>``.

Two comparisons, each learner's best fitness so far (its deterministic policy measured as
CMA-ES's fitness is), each made where ``--against`` names it (the default: both):

- ``learner=PPO``, **at equal training frames**, SB3 against torchrl: both ran ``rl.updates``
  updates of ``rl.frames_per_batch`` robot-steps, so the final rows are the same spend;
- ``learner=CMA-ES``, **at equal episodes**, each PPO against CMA-ES: at the fewest training
  episodes any PPO run of the input spent (CMA-ES spends five a fitness evaluation), where
  CMA-ES's runs got to it.

Writes ``libraries.csv`` (per arena, input, learner and axis: runs, the mean with its
percentile bootstrap 95 % interval, the median, the runs at all five goals with Wilson's
interval), ``libraries_contrasts.csv`` (the rank test, the probability of improvement with its
bootstrap interval, Holm's adjustment over every row of the file), ``libraries.md`` and
``libraries_<arena>.png`` (best so far against episodes, a column an input).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from embedrl.config import UserError, run_cli
from embedrl.report import stats, tables
from embedrl.report.compare import (
    Runs,
    common_grid,
    curve,
    first_full,
    fitness_axis,
    folder_args,
    load_learner,
    value_at,
)
from embedrl.report.draw import save
from embedrl.report.select import Against, contrasts_of
from embedrl.runs import find_jobs

PREFIXES = {"PPO.": "PPO", "SB3PPO.": "SB3 PPO"}
# the contrasts: SB3's PPO against torchrl's (equal frames), each PPO against CMA-ES (equal
# episodes)
ACCEPTS = {"learner": ("PPO", "CMA-ES")}
DEFAULT = (Against("learner", "PPO"), Against("learner", "CMA-ES"))
COLORS = {"CMA-ES": "tab:blue", "PPO": "tab:red", "SB3 PPO": "tab:green"}
ROW_COLUMNS = ["arena", "method", "learner", "axis", "budget", "runs", "mean", "low", "high",
               "median", "full", "full_low", "full_high"]
CONTRAST_COLUMNS = ["arena", "method", "axis", "budget", "learner", "against", "runs",
                    "against_runs", "p_rank", "p_holm", "prob_improvement", "pi_low", "pi_high"]


def learners(rl_folder: Path, es_folder: Path) -> dict[tuple[str, str], dict[str, Runs]]:
    """(arena, input) -> learner -> Runs, for every input that SB3's PPO ran."""
    found: dict[tuple[str, str], dict[str, Runs]] = {}
    for job in find_jobs(rl_folder):
        for prefix, learner in PREFIXES.items():
            if job.method.startswith(prefix) and job.metrics:
                runs = load_learner(job, learner)
                found.setdefault((job.arena, runs.method), {})[learner] = runs
    found = {k: v for k, v in found.items() if "SB3 PPO" in v}
    if not found:
        raise UserError(f"no SB3PPO run under {rl_folder} (python -m embedrl.rl rl=sb3)")
    for job in find_jobs(es_folder):
        if (job.arena, job.method) in found and job.metrics:
            found[(job.arena, job.method)]["CMA-ES"] = load_learner(job, "CMA-ES")
    return found


def finals_at(runs: Runs, axis: str, budget: float) -> np.ndarray | None:
    """Each run's best so far at ``budget`` on ``axis`` (None: a run stopped short of it)."""
    if min(x[-1] for x in runs.x[axis]) < budget:
        return None
    return np.array([value_at(x, y, np.array([budget]))[0]
                     for x, y in zip(runs.x[axis], runs.best[axis], strict=True)])


def summary_row(runs: Runs, axis: str, budget: float, values: np.ndarray) -> dict:
    have = values[~np.isnan(values)]          # a CMA-ES run may have no generation yet
    low, high = stats.boot_mean_ci(have) if have.size else (np.nan, np.nan)
    full = int(sum(first_full(x, g) <= budget for x, g in
                   zip(runs.x[axis], runs.goals[axis], strict=True)))
    f_low, f_high = stats.wilson(full, len(values))
    return {"arena": runs.arena, "method": runs.method, "learner": runs.learner, "axis": axis,
            "budget": budget, "runs": f"{have.size}/{len(values)}",
            "mean": float(have.mean()) if have.size else np.nan, "low": low, "high": high,
            "median": float(np.median(have)) if have.size else np.nan,
            "full": f"{full}/{len(values)}", "full_low": f_low, "full_high": f_high}


def contrast(a: Runs, b: Runs, axis: str, budget: float, fa, fb) -> dict:
    fa, fb = fa[~np.isnan(fa)], fb[~np.isnan(fb)]
    pi, low, high = stats.prob_improvement(fa, fb)
    return {"arena": a.arena, "method": a.method, "axis": axis, "budget": budget,
            "learner": a.learner, "against": b.learner, "runs": len(fa), "against_runs": len(fb),
            "p_rank": stats.rank_test(fa, fb), "prob_improvement": pi, "pi_low": low,
            "pi_high": high}


def tables_of(found, against: tuple[Against, ...] = DEFAULT) -> tuple[list[dict], list[dict]]:
    """The learners' rows at each budget, and the contrasts ``against`` names."""
    learners_against = {a.value for a in against}
    rows, contrasts = [], []
    for (_arena, _method), by in sorted(found.items()):
        sb3, ppo, es = by["SB3 PPO"], by.get("PPO"), by.get("CMA-ES")
        frames = min(x[-1] for x in sb3.x["robot_steps"])
        sb3_frames = finals_at(sb3, "robot_steps", frames)
        rows.append(summary_row(sb3, "robot_steps", frames, sb3_frames))
        if ppo is not None and (ppo_frames := finals_at(ppo, "robot_steps", frames)) is not None:
            rows.append(summary_row(ppo, "robot_steps", frames, ppo_frames))
            if "PPO" in learners_against:
                contrasts.append(contrast(sb3, ppo, "robot_steps", frames, sb3_frames,
                                          ppo_frames))
        ppos = [r for r in (sb3, ppo) if r is not None]
        episodes = min(x[-1] for r in ppos for x in r.x["episodes"])
        values = {r.learner: finals_at(r, "episodes", episodes) for r in (*ppos, es)
                  if r is not None}
        for r in (*ppos, es):
            if r is not None and values[r.learner] is not None:
                rows.append(summary_row(r, "episodes", episodes, values[r.learner]))
        if es is not None and values["CMA-ES"] is not None and "CMA-ES" in learners_against:
            for r in ppos:
                contrasts.append(contrast(r, es, "episodes", episodes, values[r.learner],
                                          values["CMA-ES"]))
    stats.holm_columns(contrasts, {"p_rank": "p_holm"})
    return rows, contrasts


def figure(arena: str, found):
    inputs = sorted(m for a, m in found if a == arena)
    fig, axes = plt.subplots(1, len(inputs), figsize=(3.6 * len(inputs), 3.4), squeeze=False,
                             sharey=True)
    for ax, method in zip(axes[0], inputs, strict=True):
        by = found[(arena, method)]
        # CMA-ES's curve to three times the PPOs' longest spend, not its whole budget
        limit = 3 * max(x[-1] for k, r in by.items() if k != "CMA-ES" for x in r.x["episodes"])
        for learner, runs in sorted(by.items()):
            grid = common_grid(runs.x["episodes"], log=True)
            grid = grid[grid <= limit] if (grid <= limit).any() else grid[:1]
            band = curve(runs, "episodes", grid)
            ax.plot(grid, band[:, 0], color=COLORS[learner], linewidth=1.6,
                    label=f"{learner} ({runs.n('episodes')} runs)")
            ax.fill_between(grid, band[:, 1], band[:, 2], color=COLORS[learner], alpha=0.15,
                            linewidth=0)
        fitness_axis(ax, method, "episodes")
    axes[0, 0].set_ylabel("best fitness so far", fontsize=8)
    fig.suptitle(f"'{arena}': SB3's PPO, torchrl's PPO and CMA-ES on the same inputs (mean, "
                 "bootstrap 95% band)", fontsize=9)
    fig.tight_layout()
    return fig


def markdown(rows: list[dict], contrasts: list[dict]) -> str:
    def at(r):
        return f"{r['budget']:,.0f} {'robot-steps' if r['axis'] == 'robot_steps' else 'episodes'}"
    lines = ["# SB3's PPO beside torchrl's PPO and CMA-ES", "",
             "Best fitness so far: the mean and its bootstrap 95 % interval over the runs that "
             "have a policy by then, the median, and the runs at all five goals within the "
             "budget with Wilson's 95 % interval (`libraries.csv`).", "",
             tables.markdown(["arena", "input", "learner", "at", "runs", "mean (95%)", "median",
                              "all five goals (95%)"], [[
                 r["arena"], r["method"], r["learner"], at(r), r["runs"],
                 tables.interval(r["mean"], r["low"], r["high"]), tables.num(r["median"]),
                 f"{r['full']} ({r['full_low']:.2f} to {r['full_high']:.2f})"] for r in rows]),
             "", "The rank test and P(learner's run > the other's) with its bootstrap 95 % "
             "interval; p after Holm's adjustment over the file's rows "
             "(`libraries_contrasts.csv`).", "",
             tables.markdown(["arena", "input", "at", "learner", "against", "runs",
                              "P(> against) (95%)", "rank p (Holm)"], [[
                 c["arena"], c["method"], at(c), c["learner"], c["against"],
                 f"{c['runs']} vs {c['against_runs']}",
                 tables.interval(c["prob_improvement"], c["pi_low"], c["pi_high"], ".2f"),
                 tables.pvalue(c["p_holm"])] for c in contrasts]), ""]
    return "\n".join(lines)


def main(argv: list[str]) -> None:
    args = folder_args("python -m embedrl.report.libraries", __doc__,
                       "PPO runs of both libraries (python -m embedrl.rl, rl=sb3)", "libraries",
                       argv, accepts=ACCEPTS, default=DEFAULT)
    against = contrasts_of(args, several=("learner",))
    found = learners(args.rl_folder, args.es_folder)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    rows, contrasts = tables_of(found, against)
    (out / "libraries.csv").write_text(tables.write_csv(rows, ROW_COLUMNS, {"budget": ".0f"}))
    (out / "libraries_contrasts.csv").write_text(tables.write_csv(
        contrasts, CONTRAST_COLUMNS, {"budget": ".0f", "p_rank": ".4g", "p_holm": ".4g"}))
    (out / "libraries.md").write_text(markdown(rows, contrasts))
    arenas = sorted({a for a, _ in found})
    for arena in arenas:
        save(figure(arena, found), out / f"libraries_{arena}.png")
    print(f"wrote {out}/libraries.md, libraries.csv, libraries_contrasts.csv, "
          f"{len(arenas)} figures")


if __name__ == "__main__":
    sys.exit(run_cli(main))
