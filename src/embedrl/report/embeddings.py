"""``python -m embedrl.report.embeddings results/embeddings results/paper --out docs/embeddings``:
which embedding makes a good learner, and is it the one that keeps neighbourhoods?

Every job of the folders whose method reduces 72 or 24 sonars to 2 dimensions, in the
obstacle arenas, is cut at the same budget (``--evals``, default 250: the generations that
reach it) so that the paper grid's Isomap and Kernel PCA jobs, further on, stand beside
the experiment's at equal evaluations.  Writes:

- ``curves_<arena>.png``: best so far against evaluations, mean of the runs with 95 % bands;
- ``summary.csv`` / ``summary.md``: final fitness with its 95 % interval, successes, and
  the measures of each fit (``embedding/measures.py``: trustworthiness, continuity,
  reconstruction error, fit time, native map against the translation);
- ``fitness_vs_trustworthiness.png``: a point per condition, both arenas;
- ``embeddings/``: each embedding's picture (the paper's Figure 7) with its measures;
- where a folder holds ``+native`` jobs (the embedding's own out-of-sample map instead of
  the translation): ``native.csv`` / ``native.md``, each beside its ``line`` job with the
  gap's Welch interval, and ``native_vs_line.png``.  summary.csv keeps the ``line`` jobs
  (the comparison's conditions).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from embedrl.cache import csv_text
from embedrl.config import UserError, run_cli
from embedrl.report.collect_runs import Job, find_jobs

ARENAS = ("one_obstacle", "two_obstacles")
SENSORS = (72, 24)
MEASURES = ("trustworthiness", "continuity", "reconstruction_mse", "fit_seconds",
            "native_gap_mean", "native_gap_p95")
COLUMNS = ["arena", "method", "family", "sensors", "projection", "runs", "evaluations",
           "final_mean", "ci95_low", "ci95_high", "success_rate", "runs_full_success",
           "evals_to_full_success_median", *MEASURES, "status", "source"]


def cut(job: Job, evals: int) -> Job:
    """``job`` with each run's rows up to the first generation reaching ``evals``."""
    metrics = {}
    for run, cols in job.metrics.items():
        reached = np.flatnonzero(cols["evaluations"] >= evals)
        end = int(reached[0]) + 1 if reached.size else len(cols["evaluations"])
        metrics[run] = {k: v[:end] for k, v in cols.items()}
    short = Job(job.path, job.arena, job.method, job.family, job.sensors, job.dim,
                min(job.max_evals, evals), job.config, metrics, job.status, job.note, job.label)
    reached_all = all(c["evaluations"][-1] >= evals for c in metrics.values())
    short.status = "finished" if reached_all and metrics else "running"
    return short


def chosen(jobs: list[Job], evals: int) -> list[Job]:
    """The jobs of the comparison, cut at ``evals``; where two folders hold one condition,
    the first folder's job is kept."""
    out, seen = [], set()
    for j in jobs:
        if (j.arena not in ARENAS or j.dim != 2 or j.sensors not in SENSORS or not j.metrics
                or j.family.startswith(("PPO", "IBP", "Alloc"))
                or "+" in j.method.replace("+native", "")):
            continue
        if (j.arena, j.method) in seen:
            continue
        seen.add((j.arena, j.method))
        out.append(cut(j, evals))
    return out


def rows_of(jobs: list[Job], roots: list[Path]) -> list[dict]:
    from omegaconf import OmegaConf

    from embedrl.embedding.measures import measures_for
    from embedrl.report.summary import row_of

    rows = []
    for j in sorted(jobs, key=lambda j: (j.arena, -j.sensors, j.family, j.method)):
        row = row_of(j)
        measures = measures_for(OmegaConf.create(j.config))
        root = next((r for r in roots if r in j.path.resolve().parents), j.path)
        row.update(family=j.family, sensors=j.sensors,
                   projection=j.config.get("embedding", {}).get("projection", "line"),
                   source=str(root), **measures)
        rows.append(row)
    return rows


NATIVE_COLUMNS = ["arena", "method", "runs_line", "runs_native", "evaluations",
                  "line_mean", "line_ci95_low", "line_ci95_high", "native_mean",
                  "native_ci95_low", "native_ci95_high", "gap", "gap_ci95_low",
                  "gap_ci95_high", "line_runs_full_success", "native_runs_full_success"]


def native_pairs(jobs: list[Job]) -> list[tuple[Job, Job]]:
    """(line job, native job) of each ``+native`` job whose ``line`` job is there too."""
    line = {(j.arena, j.method): j for j in jobs if not j.method.endswith("+native")}
    pairs = [(line[(j.arena, j.method.removesuffix("+native"))], j) for j in jobs
             if j.method.endswith("+native")
             and (j.arena, j.method.removesuffix("+native")) in line]
    return sorted(pairs, key=lambda p: (p[0].arena, -p[0].sensors, p[0].method))


def native_rows(pairs: list[tuple[Job, Job]]) -> list[dict]:
    """Final fitness of each pair and native minus line, with Welch's 95 % interval."""
    from embedrl.report.summary import finals_of, gap_ci, row_of

    rows = []
    for line, native in pairs:
        gap, glo, ghi = gap_ci(finals_of(native), finals_of(line))
        row = {"arena": line.arena, "method": line.label, "gap": gap, "gap_ci95_low": glo,
               "gap_ci95_high": ghi}
        on = {"line": row_of(line), "native": row_of(native)}
        row["evaluations"] = min(r["evaluations"] for r in on.values())
        for side, r in on.items():
            row.update({f"runs_{side}": r["runs"], f"{side}_mean": r["final_mean"],
                        f"{side}_ci95_low": r["ci95_low"], f"{side}_ci95_high": r["ci95_high"],
                        f"{side}_runs_full_success": r["runs_full_success"]})
        rows.append(row)
    return rows


def native_markdown(rows: list[dict]) -> str:
    head = ["arena", "method", "evals", "line (95% CI)", "native (95% CI)",
            "native - line (95% CI, Welch)", "runs with 5/5 (line, native)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append("| " + " | ".join([
            r["arena"], r["method"], str(r["evaluations"]),
            f"{r['line_mean']:.3f} ({r['line_ci95_low']:.3f} to {r['line_ci95_high']:.3f})",
            f"{r['native_mean']:.3f} ({r['native_ci95_low']:.3f} to "
            f"{r['native_ci95_high']:.3f})",
            f"{r['gap']:+.3f} ({r['gap_ci95_low']:+.3f} to {r['gap_ci95_high']:+.3f})",
            f"{r['line_runs_full_success']}, {r['native_runs_full_success']}"]) + " |")
    return "\n".join(lines) + "\n"


def native_figure(pairs: list[tuple[Job, Job]]):
    """Best so far of each pair: the translation solid, the native map dashed."""
    import matplotlib.pyplot as plt

    from embedrl.report.curves import SENSOR_COLORS, curve

    arenas = sorted({line.arena for line, _ in pairs})
    fig, axes = plt.subplots(1, len(arenas), figsize=(6 * len(arenas), 4.2), squeeze=False)
    for ax, arena in zip(axes[0], arenas, strict=True):
        for line, native in (p for p in pairs if p[0].arena == arena):
            color = SENSOR_COLORS.get(line.sensors)
            for job, style, what in ((line, "-", "line"), (native, "--", "native")):
                x, m, lo, hi = curve(job)
                ax.plot(x, m, style, color=color,
                        label=f"{line.label} {what} ({len(job.metrics)} runs)")
                ax.fill_between(x, lo, hi, color=color, alpha=0.12)
        ax.set_title(arena, fontsize=10)
        ax.set_xlabel("evaluations")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    axes[0][0].set_ylabel("best fitness so far, mean of runs (95 % CI)")
    fig.suptitle("The encoder itself (native) against the paper's translation (line)",
                 fontsize=10)
    fig.tight_layout()
    return fig


def to_markdown(rows: list[dict]) -> str:
    head = ["arena", "method", "runs", "evals", "final fitness (95% CI)", "success rate",
            "runs with 5/5", "trustworthiness", "continuity", "reconstruction MSE",
            "fit (s)", "native vs line (mean)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def num(v, fmt):
        return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)

    for r in rows:
        lines.append("| " + " | ".join([
            r["arena"], r["method"], str(r["runs"]), str(r["evaluations"]),
            f"{r['final_mean']:.3f} ({r['ci95_low']:.3f} to {r['ci95_high']:.3f})",
            f"{r['success_rate']:.2f}", r["runs_full_success"],
            num(r["trustworthiness"], ".3f"), num(r["continuity"], ".3f"),
            num(r["reconstruction_mse"], ".2e"), num(r["fit_seconds"], ".1f"),
            num(r["native_gap_mean"], ".3f")]) + " |")
    return "\n".join(lines) + "\n"


def scatter_figure(rows: list[dict]):
    """Final fitness (mean, 95 % interval) against trustworthiness, a point per condition."""
    import matplotlib.pyplot as plt
    from scipy import stats

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), sharey=True)
    families = sorted({r["family"] for r in rows})
    colors = {f: plt.cm.tab10(i % 10) for i, f in enumerate(families)}
    for ax, measure in zip(axes, ("trustworthiness", "continuity"), strict=True):
        for r in rows:
            marker = "o" if r["arena"] == "one_obstacle" else "s"
            face = colors[r["family"]] if r["sensors"] == 72 else "white"
            low, high = r["final_mean"] - r["ci95_low"], r["ci95_high"] - r["final_mean"]
            ax.errorbar(r[measure], r["final_mean"], yerr=[[low], [high]],
                        fmt=marker, color=colors[r["family"]], mfc=face, ms=7, capsize=2)
        rho = stats.spearmanr([r[measure] for r in rows], [r["final_mean"] for r in rows])
        ax.set_title(f"Spearman's rank correlation {rho.statistic:+.2f} over {len(rows)} "
                     "conditions", fontsize=9)
        ax.set_xlabel(f"{measure} of the fit (k = 10)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("final best fitness, mean of runs (95 % CI)")
    handles = [plt.Line2D([], [], color=colors[f], marker="o", ls="", label=f) for f in families]
    handles += [plt.Line2D([], [], color="gray", marker="o", ls="", label="one_obstacle"),
                plt.Line2D([], [], color="gray", marker="s", ls="", label="two_obstacles"),
                plt.Line2D([], [], color="gray", marker="o", mfc="white", ls="",
                           label="24 sonars (filled: 72)")]
    axes[1].legend(handles=handles, fontsize=8, loc="best")
    fig.suptitle("Does an embedding that keeps neighbourhoods make a better learner?",
                 fontsize=10)
    fig.tight_layout()
    return fig


def comparison_args(argv: list[str], name: str, doc: str) -> argparse.Namespace:
    """The command line of a comparison at one budget (``python -m embedrl.report.<name>
    results/<name> results/paper --out docs/<name> [--evals 250]``), checked."""
    ap = argparse.ArgumentParser(prog=f"python -m embedrl.report.{name}", description=doc,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", type=Path, nargs="+", metavar="folder",
                    help=f"multirun folders (results/{name} results/paper)")
    ap.add_argument("--out", type=Path, default=Path(f"docs/{name}"))
    ap.add_argument("--evals", type=int, default=250, help="the budget every job is cut at")
    args = ap.parse_args(argv)
    for folder in args.folders:
        if not folder.is_dir():
            raise UserError(f"{folder} is not a folder: give multirun folders such as "
                            f"results/{name} results/paper")
    if args.evals < 1:
        raise UserError(f"--evals {args.evals}: expected a budget >= 1")
    return args


def main(argv: list[str]) -> None:
    args = comparison_args(argv, "embeddings", __doc__)
    jobs = chosen([j for f in args.folders for j in find_jobs(f)], args.evals)
    if not jobs:
        raise UserError(f"no job reducing 72 or 24 sonars to 2 dims in {', '.join(ARENAS)} "
                        f"under {' '.join(map(str, args.folders))}")
    from embedrl.report.curves import arena_figure
    from embedrl.report.draw import save

    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    pairs = native_pairs(jobs)
    jobs = [j for j in jobs if not j.method.endswith("+native")]
    rows = rows_of(jobs, [f.resolve() for f in args.folders])
    (out / "summary.csv").write_text(csv_text(
        [{k: (f"{v:.4f}" if isinstance(v, float) and k != "reconstruction_mse" else v)
          for k, v in r.items()} for r in rows], COLUMNS))
    table = to_markdown(rows)
    (out / "summary.md").write_text(table)
    for arena in sorted({j.arena for j in jobs}):
        save(arena_figure(arena, jobs, max_columns=4), out / f"curves_{arena}.png")
    save(scatter_figure(rows), out / "fitness_vs_trustworthiness.png")
    from embedrl.report.__main__ import _embedding_pictures
    _embedding_pictures(jobs, out / "embeddings")
    if pairs:
        native = native_rows(pairs)
        (out / "native.csv").write_text(csv_text(
            [{k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()}
             for r in native], NATIVE_COLUMNS))
        (out / "native.md").write_text(native_markdown(native))
        save(native_figure(pairs), out / "native_vs_line.png")
    print(f"wrote {out}: {len(rows)} conditions"
          + (f", {len(pairs)} native pairs" if pairs else ""))


if __name__ == "__main__":
    sys.exit(run_cli(main))
