"""``python -m embedrl.report.compare results/rl results/paper --out docs/rl``: PPO beside
CMA-ES on the same inputs, at equal episodes and at equal robot-steps.

The first folder holds PPO jobs (``python -m embedrl.rl``, methods ``PPO.<method>``), the
second the evolution jobs of the same methods and arenas.  Episodes are counted as the
learners spend them: CMA-ES five per fitness evaluation, PPO its training episodes (its
measurements of the deterministic policy, five episodes every ``rl.eval_every`` updates, are
not counted, as CMA-ES's fitness is its only measurement).  CMA-ES's robot-steps come from
``robot_steps.csv`` (``python -m embedrl.evaluate.steps``, which runs the generations again
and counts them); the runs it counted are the CMA-ES curve on that axis.

A run's best fitness so far is a step function of what it has spent; the mean over runs, with
its percentile bootstrap 95 % band, is taken at each point of a common grid where every run
has a value.

Writes ``compare_<arena>.png`` (a column per input; episodes on top, robot-steps below) and
``compare.md`` / ``compare.csv``: per arena and input, each learner's best so far at the
budget both reached (PPO's fewest episodes, or robot-steps, over its runs), with intervals,
the runs that found a policy reaching all five goals and the median spent to get there; and
for PPO the difference each reduction makes against the raw sonars of the same learner
(``--against input=raw``, the default: the IBP of the most sonars in the arena; or
``input=METHOD``), with Welch's interval, the rank test with Holm's adjustment over the file,
the probability of improvement with its interval.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import NullFormatter

from embedrl.config import UserError, run_cli
from embedrl.report import stats, tables
from embedrl.report.draw import save
from embedrl.report.select import Against, against_option, contrasts_of
from embedrl.runs import find_jobs, parse_method, read_steps

AXES = ("episodes", "robot_steps")
# the contrast: PPO with each input against PPO with one input (raw: the most raw sonars)
ACCEPTS = {"input": None}
DEFAULT = (Against("input", "raw"),)
LEARNER_COLORS = {"CMA-ES": "tab:blue", "PPO": "tab:red"}


@dataclass
class Runs:
    """One learner's runs of one condition: per run, spent (episodes and robot-steps) and
    best fitness so far at each of its rows, and the goals of the row's policy."""

    learner: str                  # CMA-ES | PPO | SB3 PPO (report/libraries.py)
    arena: str
    method: str                   # without the learner's prefix: IBP.72, Isomap.72.2
    x: dict[str, list[np.ndarray]]   # axis -> per run
    best: dict[str, list[np.ndarray]]
    goals: dict[str, list[np.ndarray]]

    def n(self, axis: str) -> int:
        return len(self.x[axis])


def value_at(x: np.ndarray, y: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The step function through rows (x ascending, y its value from x on) at ``at``;
    NaN before the first row."""
    idx = np.searchsorted(x, at, side="right") - 1
    out = np.where(idx >= 0, y[np.clip(idx, 0, None)], np.nan)
    return out.astype(float)


def common_grid(xs: list[np.ndarray], points: int = 200, log: bool = False) -> np.ndarray:
    """Points from the latest first row to the earliest last row of the runs ``xs`` (evenly
    spaced, or evenly on a log scale)."""
    lo, hi = max(x[0] for x in xs), min(x[-1] for x in xs)
    if hi <= lo:
        return np.array([lo])
    return np.geomspace(lo, hi, points) if log else np.linspace(lo, hi, points)


def first_full(x: np.ndarray, goals: np.ndarray) -> float:
    """What a run had spent when a policy of its first reached all five goals (inf: never)."""
    hit = np.flatnonzero(goals >= 5)
    return float(x[hit[0]]) if hit.size else np.inf


def load_learner(job, learner: str) -> Runs:
    """``Runs`` of a report Job (PPO: its own robot_steps column; CMA-ES: robot_steps.csv,
    for the runs it counted)."""
    method = job.method if learner == "CMA-ES" else job.method.split(".", 1)[1]
    runs = Runs(learner, job.arena, method, {a: [] for a in AXES}, {a: [] for a in AXES},
                {a: [] for a in AXES})
    counted = {}
    if learner == "CMA-ES" and (job.path / "robot_steps.csv").is_file():
        counted = read_steps(job.path / "robot_steps.csv")
    for r, cols in sorted(job.metrics.items()):
        episodes = cols["evaluations"] * 5
        runs.x["episodes"].append(episodes)
        runs.best["episodes"].append(cols["best_so_far"])
        runs.goals["episodes"].append(cols["successes"])
        if learner != "CMA-ES":           # a PPO learner counts its own frames
            steps = cols["robot_steps"]
        elif r in counted:
            steps = counted[r]["robot_steps"]
        else:
            continue
        n = min(len(steps), len(episodes))
        runs.x["robot_steps"].append(np.asarray(steps[:n], dtype=float))
        runs.best["robot_steps"].append(cols["best_so_far"][:n])
        runs.goals["robot_steps"].append(cols["successes"][:n])
    return runs


def pair_jobs(rl_folder: Path, es_folder: Path) -> list[tuple[Runs, Runs]]:
    """(CMA-ES, PPO) for every PPO job whose method and arena the evolution folder has."""
    ppo = [j for j in find_jobs(rl_folder) if j.method.startswith("PPO.") and j.metrics]
    if not ppo:
        raise UserError(f"no PPO run under {rl_folder} (folders written by python -m embedrl.rl)")
    es = {(j.arena, j.method): j for j in find_jobs(es_folder)
          if not j.method.startswith("PPO.") and j.metrics}
    pairs = [(load_learner(es[(j.arena, j.method[4:])], "CMA-ES"), load_learner(j, "PPO"))
             for j in ppo if (j.arena, j.method[4:]) in es]
    if not pairs:
        raise UserError(f"none of the PPO methods under {rl_folder} has an evolution job of the "
                        f"same method and arena under {es_folder}")
    return pairs


def curve(runs: Runs, axis: str, grid: np.ndarray) -> np.ndarray:
    """[len(grid), 3] mean, low, high over runs of best so far on ``grid`` (the mean's
    percentile bootstrap band)."""
    ys = np.stack([value_at(x, y, grid) for x, y in zip(runs.x[axis], runs.best[axis],
                                                         strict=True)])
    low, high = stats.boot_band(ys)
    return np.stack([ys.mean(axis=0), low, high], axis=1)


def budget_row(es: Runs, ppo: Runs, axis: str) -> dict | None:
    """Both learners at PPO's smallest spend on ``axis`` (where CMA-ES has got to it)."""
    if not es.n(axis) or not ppo.n(axis):
        return None
    budget = min(x[-1] for x in ppo.x[axis])
    row = {"arena": es.arena, "method": es.method, "axis": axis, "budget": budget}
    for runs in (es, ppo):
        if min(x[-1] for x in runs.x[axis]) < budget:
            return None                   # CMA-ES's counted generations stop short of it
        values = np.array([value_at(x, y, np.array([budget]))[0]
                           for x, y in zip(runs.x[axis], runs.best[axis], strict=True)])
        # a CMA-ES run whose first generation is not over at the budget has no policy yet:
        # the mean is over the runs that have one, and "runs" says how many of how many
        have = values[~np.isnan(values)]
        m, (lo, hi) = (float(have.mean()), stats.boot_mean_ci(have)) if have.size else (
            np.nan, (np.nan, np.nan))
        spent = np.array([first_full(x, g) for x, g in zip(runs.x[axis], runs.goals[axis],
                                                           strict=True)])
        key = runs.learner.lower().replace("-", "")
        row |= {f"{key}_runs": f"{have.size}/{len(values)}", f"{key}_mean": m, f"{key}_low": lo,
                f"{key}_high": hi,
                f"{key}_full": f"{int((spent <= budget).sum())}/{len(spent)}",
                f"{key}_to_full_median": float(np.median(spent))}
    return row


def reduction_rows(pairs: list[tuple[Runs, Runs]], against: str = "raw") -> list[dict]:
    """PPO with each input against PPO with the input ``against`` (``raw``: the most raw
    sonars), per arena, at the end of both: the gap with Welch's 95 % interval, the rank
    test (Holm over the rows), and the probability of improvement with its interval.  An
    arena without the reference has no rows."""
    out = []
    for arena in sorted({p.arena for _, p in pairs}):
        ppo = {p.method: p for _, p in pairs if p.arena == arena}
        if against == "raw":
            raw = [m for m in ppo if m.count(".") == 1]
            ref = max(raw, key=lambda m: int(m.split(".")[1])) if raw else None
        else:
            ref = against if against in ppo else None
        if ref is None:
            continue
        base = np.array([y[-1] for y in ppo[ref].best["episodes"]])
        for m, runs in ppo.items():
            if m == ref:
                continue
            finals = np.array([y[-1] for y in runs.best["episodes"]])
            out.append({"arena": arena, "method": f"PPO.{m}", "minus": f"PPO.{ref}",
                        **stats.two_sets(finals, base)})
    stats.holm_columns(out, {"p_rank": "p_holm"})
    return out


REDUCTION_COLUMNS = ["arena", "method", "minus", "gap", "welch_low", "welch_high", "p_rank",
                     "p_holm", "prob_improvement", "pi_low", "pi_high"]


def fitness_axis(ax, title: str, xlabel: str) -> None:
    """A best-so-far panel of this figure and report.libraries': spend on a log scale,
    fitness from -0.1 to 0.55 with a line at each goal's 0.1."""
    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_title(title, fontsize=9)
    ax.set_xlabel(xlabel, fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_ylim(-0.1, 0.55)
    for k in range(1, 6):
        ax.axhline(0.1 * k, color="0.9", linewidth=0.5, zorder=0)
    ax.legend(fontsize=7, loc="lower right")


def figure(arena: str, pairs: list[tuple[Runs, Runs]]):

    # raw sonars first, most to fewest, then the reductions
    pairs = sorted((p for p in pairs if p[0].arena == arena),
                   key=lambda p: ((f := parse_method(p[0].method))[2] is not None, f[0], -f[1]))
    fig, axes = plt.subplots(2, len(pairs), figsize=(3.4 * len(pairs), 6.2), squeeze=False,
                             sharey=True, sharex="row")
    for c, (es, ppo) in enumerate(pairs):
        for r, axis in enumerate(AXES):
            ax = axes[r, c]
            for runs in (es, ppo):
                if not runs.n(axis):
                    continue
                grid = common_grid(runs.x[axis], log=True)
                stats_ = curve(runs, axis, grid)
                color = LEARNER_COLORS[runs.learner]
                label = f"{runs.learner} ({runs.n(axis)} runs)"
                if len(grid) == 1:
                    ax.errorbar(grid, stats_[:, 0], yerr=[stats_[:, 0] - stats_[:, 1],
                                                          stats_[:, 2] - stats_[:, 0]],
                                fmt="o", color=color, capsize=3, label=label)
                    continue
                ax.plot(grid, stats_[:, 0], color=color, linewidth=1.6, label=label)
                ax.fill_between(grid, stats_[:, 1], stats_[:, 2], color=color, alpha=0.15,
                                linewidth=0)
            fitness_axis(ax, es.method if r == 0 else "",
                         "episodes" if axis == "episodes" else "robot-steps")
            if c == 0:
                ax.set_ylabel("best fitness so far", fontsize=8)
    fig.suptitle(f"'{arena}': PPO and CMA-ES on the same inputs, mean over runs with a "
                 "bootstrap 95% band", fontsize=10)
    fig.tight_layout()
    return fig


def _table(rows: list[dict], columns: list[str]) -> str:
    def cell(v):
        if isinstance(v, float) and np.isnan(v):
            return "no generation yet"
        return tables.num(v, ".3f" if abs(v) < 10 else ",.0f") if isinstance(v, float) else (
            tables.MISSING_MD if v is None else str(v))
    return tables.markdown(columns, [[cell(r.get(c)) for c in columns] for r in rows])


READABLE = ["arena", "input", "at", "CMA-ES best so far", "CMA-ES all five goals",
            "PPO best so far", "PPO all five goals"]


def _readable(row: dict) -> dict:
    """A compare.csv row as the markdown table shows it: a cell per learner and measure."""
    def best(key):
        if np.isnan(row[f"{key}_mean"]):
            return "no generation yet"
        k, n = row[f"{key}_runs"].split("/")
        runs = "" if k == n else f" [{k}/{n}]"
        return (f"{row[f'{key}_mean']:.3f} ({row[f'{key}_low']:.3f} to "
                f"{row[f'{key}_high']:.3f}){runs}")

    def full(key):
        median = row[f"{key}_to_full_median"]
        return f"{row[f'{key}_full']}, median {'inf' if np.isinf(median) else f'{median:,.0f}'}"
    unit = "episodes" if row["axis"] == "episodes" else "robot-steps"
    return {"arena": row["arena"], "input": row["method"], "at": f"{row['budget']:,.0f} {unit}",
            "CMA-ES best so far": best("cmaes"), "CMA-ES all five goals": full("cmaes"),
            "PPO best so far": best("ppo"), "PPO all five goals": full("ppo")}


def folder_args(prog: str, doc: str, rl_help: str, out_name: str, argv: list[str], *,
                accepts: dict, default: tuple[Against, ...]):
    """``RL_FOLDER ES_FOLDER [--out OUT] [--against KEY=VALUE ...]`` of this command and
    ``report.libraries``: both folders checked, ``out`` defaulting to
    ``RL_FOLDER/<out_name>``, the contrasts those ``accepts`` takes."""
    ap = argparse.ArgumentParser(prog=prog, description=doc,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rl_folder", type=Path, help=rl_help)
    ap.add_argument("es_folder", type=Path, help="evolution runs of the same methods")
    ap.add_argument("--out", type=Path, help=f"where to write (default RL_FOLDER/{out_name})")
    against_option(ap, accepts, default)
    args = ap.parse_args(argv)
    for folder in (args.rl_folder, args.es_folder):
        if not folder.is_dir():
            raise UserError(f"{folder} is not a folder")
    args.out = args.out or args.rl_folder / out_name
    return args


def main(argv: list[str]) -> None:
    args = folder_args("python -m embedrl.report.compare", __doc__,
                       "PPO runs (python -m embedrl.rl)", "compare", argv, accepts=ACCEPTS,
                       default=DEFAULT)
    (against,) = contrasts_of(args)
    pairs = pair_jobs(args.rl_folder, args.es_folder)
    inputs = sorted({ppo.method for _, ppo in pairs})
    if against.value not in ("raw", *inputs):
        raise UserError(f"--against input={against.value}: PPO ran none; its inputs here are "
                        f"{', '.join(inputs)} (or raw: the most raw sonars)")
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    arenas = sorted({es.arena for es, _ in pairs})
    for arena in arenas:
        save(figure(arena, pairs), out / f"compare_{arena}.png")
    budgets = [row for es, ppo in pairs for axis in AXES
               if (row := budget_row(es, ppo, axis)) is not None]
    reductions = reduction_rows(pairs, against.value)
    columns = ["arena", "method", "axis", "budget"] + [
        f"{k}_{c}" for k in ("cmaes", "ppo")
        for c in ("runs", "mean", "low", "high", "full", "to_full_median")]
    (out / "compare.csv").write_text(tables.write_csv(budgets, columns, {
        "budget": ".0f", "cmaes_to_full_median": ".0f", "ppo_to_full_median": ".0f"}))
    (out / "reductions.csv").write_text(tables.write_csv(reductions, REDUCTION_COLUMNS, {
        "p_rank": ".4g", "p_holm": ".4g"}))
    md = ["# PPO beside CMA-ES", "",
          "Best fitness so far at the budget both learners reached (PPO's smallest spend over "
          "its runs): the mean and its bootstrap 95 % interval over the runs that have a "
          "policy by then "
          "(a CMA-ES run has none before its first generation ends; `[k/n]` says how many "
          "have one when not all do). *All five goals*: the runs whose policy reached them "
          "within the budget, and the median, over all of a learner's runs, of what it had "
          "spent when it first did (inf: fewer than half did, within what was run or "
          "counted).", "", _table([_readable(r) for r in budgets], READABLE),
          "## What the reduction does for PPO", "",
          "Final best fitness so far, PPO with each input against PPO with "
          + ("the most raw sonars" if against.value == "raw" else against.value)
          + ": the difference of the means (Welch 95 % interval), P(input's run > raw "
          "run) with its bootstrap interval, the rank test's p with Holm's adjustment over "
          "the rows (`reductions.csv`).", "",
          tables.markdown(["arena", "method", "against", "difference (Welch 95%)",
                           "P(> against) (95%)", "rank p (Holm)"], [[
              r["arena"], r["method"], r["minus"],
              tables.interval(r["gap"], r["welch_low"], r["welch_high"], "+.3f"),
              tables.interval(r["prob_improvement"], r["pi_low"], r["pi_high"], ".2f"),
              tables.pvalue(r["p_holm"])] for r in reductions])]
    md += [f"![{a}](compare_{a}.png)\n" for a in arenas]
    (out / "compare.md").write_text("\n".join(md))
    print(_table(budgets, ["arena", "method", "axis", "budget", "cmaes_mean", "ppo_mean",
                           "cmaes_full", "ppo_full"]), end="")
    print(f"wrote {out}/compare.md, compare.csv, {len(arenas)} figures")


if __name__ == "__main__":
    sys.exit(run_cli(main))
