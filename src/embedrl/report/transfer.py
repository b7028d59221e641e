"""The held-out worlds' tables and figure, from the rows ``python -m embedrl.evaluate
FOLDER worlds=generated`` writes (``transfer_runs.csv``).

``python -m embedrl.report.transfer FOLDER [--against ARENA] [--worlds-seed 0]
[--obstacles 2]`` writes into FOLDER (or ``--out``):

- ``transfer.csv``: per trained arena and method, the runs, worlds, the mean over runs of a
  run's mean fitness over the worlds with its percentile bootstrap 95 % interval (runs are
  the independent units), the median, the shares of episodes reaching the goal, bumping
  and timing out, the runs' best fitness in the arena they were trained in and the worlds
  it sums (``arena.per_generation``, else 1);
- ``transfer_contrasts.csv``: each reduction without variants against IBP over the same
  sonars and each variant (``Isomap.72.2+align``) against its base (``names.MethodId``'s
  ``raw`` and ``base``), in the same trained arena, and with ``--against ARENA`` each method
  trained elsewhere against itself trained in ARENA (the gap of the means with its
  percentile bootstrap interval and Welch's, Mann-Whitney's rank test with Holm over the
  file's rows, the probability of improvement);
- ``transfer.png``: the means with their intervals, a panel per trained arena;
- ``transfer.md``: the summary and the contrasts as markdown tables.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from embedrl.config import UserError, run_cli
from embedrl.names import MethodId
from embedrl.report import stats, tables
from embedrl.report.draw import save
from embedrl.report.summary import worlds_of
from embedrl.runs import find_jobs, read_transfer_rows

COLUMNS = ["arena", "method", "runs", "worlds", "obstacles", "mean", "boot_low", "boot_high",
           "median", "goal_share", "bump_share", "timeout_share", "trained_mean",
           "trained_worlds"]
CONTRAST_COLUMNS = ["arena", "method", "against", "against_arena", "comparison", "runs",
                    "against_runs", "gap", "boot_low", "boot_high", "welch_low", "welch_high",
                    "p_rank", "p_holm", "prob_improvement", "pi_low", "pi_high"]
P_FORMATS = {"p_rank": ".4g", "p_holm": ".4g"}



def per_run(rows: list[dict]) -> dict[tuple[str, str], dict]:
    """(arena, method) -> per run: its mean fitness over the worlds (``fitness`` [runs], in
    run order), its best fitness where it was trained, and the episodes' outcome counts."""
    groups: dict = {}
    for r in rows:
        g = groups.setdefault((r["arena"], r["method"]), {})
        g.setdefault(r["run"], []).append(r)
    out = {}
    for key, runs in groups.items():
        order = sorted(runs)
        out[key] = {
            "fitness": np.array([np.mean([w["fitness"] for w in runs[r]]) for r in order]),
            "trained": np.array([runs[r][0]["trained_fitness"] for r in order]),
            "worlds": len(runs[order[0]]), "obstacles": runs[order[0]][0]["obstacles"],
            **{k: sum(w[k] for r in order for w in runs[r])
               for k in ("goals", "bumps", "timeouts", "starts")}}
    return out


def summary_rows(rows: list[dict], trained_worlds: dict[str, int] | None = None) -> list[dict]:
    """Per trained arena and method (``trained_worlds``: the worlds a generation a trained
    arena's fitness sums, default 1)."""
    out = []
    for (arena, method), g in sorted(per_run(rows).items()):
        low, high = stats.boot_mean_ci(g["fitness"])
        out.append({"arena": arena, "method": method, "runs": len(g["fitness"]),
                    "worlds": g["worlds"], "obstacles": g["obstacles"],
                    "mean": float(g["fitness"].mean()), "boot_low": low, "boot_high": high,
                    "median": float(np.median(g["fitness"])),
                    "goal_share": g["goals"] / g["starts"], "bump_share": g["bumps"] / g["starts"],
                    "timeout_share": g["timeouts"] / g["starts"],
                    "trained_mean": float(g["trained"].mean()),
                    "trained_worlds": (trained_worlds or {}).get(arena, 1)})
    return out


def ibp_of(method: str) -> str | None:
    """The raw-readings condition a reduction without variants is compared with: IBP over
    its sonars (``MethodId.raw``)."""
    m = MethodId.parse(method)
    return str(m.raw) if m.raw is not None and not m.variants else None


def pairs(keys: set[tuple[str, str]], against: str | None = None
          ) -> list[tuple[tuple[str, str], tuple[str, str], str]]:
    """(trained arena, method) pairs to compare, each with its rule: a reduction against
    IBP over the same sonars and a variant against its base, in its arena; with ``against``
    an arena, each method trained in another arena against itself trained there."""
    if against is not None and against not in {a for a, _ in keys}:
        raise UserError(f"against = {against!r}: expected a trained arena of these runs, "
                        f"one of {', '.join(sorted({a for a, _ in keys}))}")
    out = []
    for arena, method in sorted(keys):
        base = MethodId.parse(method).against("base")
        for other, rule in ((ibp_of(method), "against the raw sonars"),
                            (str(base) if base else None, "against its base")):
            if other is not None and (arena, other) in keys:
                out.append(((arena, method), (arena, other), rule))
    if against is not None:
        out += [((arena, method), (against, method), f"against training in {against}")
                for arena, method in sorted(keys)
                if arena != against and (against, method) in keys]
    return out


def contrast_rows(rows: list[dict], against: str | None = None) -> list[dict]:
    table = per_run(rows)
    out = []
    for (arena, method), (ref_arena, ref_method), rule in pairs(set(table), against):
        mine, ref = table[(arena, method)]["fitness"], table[(ref_arena, ref_method)]["fitness"]
        low, high = stats.boot_gap_ci(mine, ref)
        out.append({"arena": arena, "method": method, "against": ref_method,
                    "against_arena": ref_arena, "comparison": rule,
                    "runs": len(mine), "against_runs": len(ref), "boot_low": low,
                    "boot_high": high, **stats.two_sets(mine, ref)})
    stats.holm_columns(out, {"p_rank": "p_holm"})
    return out


def write_reports(rows: list[dict], folder: Path, against: str | None = None,
                  trained_worlds: dict[str, int] | None = None) -> list[Path]:
    if not rows:
        raise UserError("no transfer row to report")
    written = [folder / "transfer.csv", folder / "transfer.png", folder / "transfer.md"]
    summary = summary_rows(rows, trained_worlds)
    written[0].write_text(tables.write_csv(summary, COLUMNS, P_FORMATS))
    save(transfer_figure(summary), written[1])
    contrasts = contrast_rows(rows, against)
    written[2].write_text(transfer_markdown(summary, contrasts))
    if contrasts:
        written.append(folder / "transfer_contrasts.csv")
        written[3].write_text(tables.write_csv(contrasts, CONTRAST_COLUMNS, P_FORMATS))
    return written


def transfer_markdown(summary: list[dict], contrasts: list[dict]) -> str:
    """The summary as markdown (by trained arena, best held-out mean first), then the
    reductions against IBP over the same sonars."""
    summary = sorted(summary, key=lambda r: (r["arena"], -r["mean"]))
    text = tables.markdown(
        ["trained in", "method", "runs", "held-out fitness (bootstrap 95%)", "goal",
         "bump", "time-out", "trained-in fitness (a world)"],
        [[r["arena"], r["method"], str(r["runs"]),
          tables.interval(r["mean"], r["boot_low"], r["boot_high"]),
          f"{r['goal_share']:.0%}", f"{r['bump_share']:.0%}", f"{r['timeout_share']:.0%}",
          tables.num(r["trained_mean"] / r["trained_worlds"])] for r in summary])
    if contrasts:
        text += "\n" + tables.markdown(
            ["trained in", "method", "against", "difference (bootstrap 95%)",
             "P(method > against) (95%)", "rank p (Holm)"],
            [[r["arena"], r["method"], r["against"] + (
                f" trained in {r['against_arena']}" if r["against_arena"] != r["arena"] else ""),
              tables.interval(r["gap"], r["boot_low"], r["boot_high"], "+.3f"),
              tables.interval(r["prob_improvement"], r["pi_low"], r["pi_high"], ".2f"),
              tables.pvalue(r["p_holm"])] for r in contrasts])
    return text


def transfer_figure(summary: list[dict]):
    """Per trained arena: each method's mean fitness over the held-out worlds (bootstrap 95 %
    interval over runs, filled) beside its best fitness where it was trained (hollow; a
    world's share of it where a generation's fitness summed several)."""
    arenas = sorted({r["arena"] for r in summary})
    height = max(3.0, 0.28 * max(sum(r["arena"] == a for r in summary) for a in arenas) + 1.6)
    fig, axes = plt.subplots(1, len(arenas), squeeze=False, sharex=True,
                             figsize=(6.2 * len(arenas), height))
    for ax, arena in zip(axes[0], arenas, strict=True):
        mine = sorted((r for r in summary if r["arena"] == arena), key=lambda r: r["mean"])
        y = np.arange(len(mine))
        mean = np.array([r["mean"] for r in mine])
        err = np.array([[r["mean"] - r["boot_low"] for r in mine],
                        [r["boot_high"] - r["mean"] for r in mine]])
        ax.errorbar(mean, y, xerr=err, fmt="o", ms=4, capsize=2, label="held-out worlds")
        k = mine[0]["trained_worlds"]
        ax.plot([r["trained_mean"] / k for r in mine], y, "o", mfc="none", ms=5, color="0.4",
                label=f"trained in {arena}" + (f" (over {k}, a world's share)" if k > 1 else ""))
        ax.set_yticks(y, [r["method"] for r in mine], fontsize=7)
        ax.set_xlabel("fitness (mean over runs, bootstrap 95 %)")
        ax.set_title(f"trained in {arena}: {mine[0]['worlds']} held-out worlds", fontsize=9)
        ax.grid(alpha=0.3, axis="x")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
    fig.tight_layout()
    return fig


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(prog="python -m embedrl.report.transfer", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder", type=Path,
                    help="a folder with transfer_runs.csv (python -m embedrl.evaluate FOLDER "
                         "worlds=generated)")
    ap.add_argument("--against", metavar="ARENA",
                    help="also each method trained elsewhere against itself trained in ARENA")
    ap.add_argument("--worlds-seed", type=int, default=0, help="the held-out worlds' seed")
    ap.add_argument("--obstacles", type=int, default=2, help="the held-out worlds' blocks")
    ap.add_argument("--out", type=Path, help="where to write (default: the folder)")
    args = ap.parse_args(argv)
    path = args.folder / "transfer_runs.csv"
    if not path.is_file():
        raise UserError(f"{path}: no such file; python -m embedrl.evaluate {args.folder} "
                        "worlds=generated writes it")
    rows = [r for r in read_transfer_rows(path)
            if (r["worlds_seed"], r["obstacles"]) == (args.worlds_seed, args.obstacles)]
    if not rows:
        raise UserError(f"{path}: no row of --worlds-seed {args.worlds_seed} --obstacles "
                        f"{args.obstacles}")
    trained_worlds = {j.arena: worlds_of(j) for j in find_jobs(args.folder)
                      if j.status == "finished"}
    out = args.out or args.folder
    out.mkdir(parents=True, exist_ok=True)
    written = write_reports(rows, out, against=args.against, trained_worlds=trained_worlds)
    print("wrote " + ", ".join(str(p) for p in written))


if __name__ == "__main__":
    sys.exit(run_cli(main))
