"""``python -m embedrl.report.embeddings results/embeddings results/paper --out docs/embeddings``:
which embedding makes a good learner, and is it the one that keeps neighbourhoods?

Every job of the folders whose method reduces 72 or 24 sonars to 2 dimensions, in the
obstacle arenas, is cut at the same budget (``--evals``, default 250: the generations that
reach it) so that the paper grid's Isomap and Kernel PCA jobs, further on, stand beside
the experiment's at equal evaluations.  Writes:

- ``curves_<arena>.png``: best so far against evaluations, mean of the runs with bootstrap
  95 % bands;
- ``summary.csv`` / ``summary.md``: the summary's columns (``report/summary.py``) and the
  measures of each fit (``embedding/measures.py``: trustworthiness, continuity,
  reconstruction error, fit time, native map against the translation);
- ``families.csv`` / ``families.md``: each embedding's runs pooled over its conditions (the
  two arenas, 72 and 24 sonars): the summary's columns, and against one family's pooled runs
  (``--against family=Isomap``, the paper's: the default) the rank test with Holm's
  adjustment over the file and the probability of improvement with its interval;
- ``fitness_vs_trustworthiness.png`` and ``correlation.csv``: a point per condition, both
  arenas, with Spearman's rank correlation of final fitness and each measure, and its
  p-value, over every condition and over those of each family left out in turn;
- ``embeddings/``: each embedding's picture (the paper's Figure 7) with its measures;
- where a folder holds ``+native`` jobs (the embedding's own out-of-sample map instead of
  the translation) and the contrast ``projection=line`` is asked for (the default):
  ``native.csv`` / ``native.md``, each beside its ``line`` job: the gap
  with Welch's interval, the rank test (Holm over the file), the probability that a native
  run ends above a line run with its interval; and ``native_vs_line.png``.  summary.csv
  keeps the ``line`` jobs (the comparison's conditions).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from scipy import stats as scipy_stats

from embedrl.config import UserError, run_cli
from embedrl.evolution.spec import RunSpec
from embedrl.names import MethodId
from embedrl.report import stats, tables
from embedrl.report.curves import SENSOR_COLORS, arena_figure, curve
from embedrl.report.draw import save
from embedrl.report.select import Against, comparison_args, contrasts_of, first_of_each, source_of
from embedrl.report.summary import COLUMNS as SUMMARY_COLUMNS
from embedrl.report.summary import FORMATS as SUMMARY_FORMATS
from embedrl.report.summary import describe, ert_text, finals_of, row_of, success_text, time_to_full
from embedrl.runs import Job, find_jobs

ARENAS = ("one_obstacle", "two_obstacles")
SENSORS = (72, 24)
MEASURES = ("trustworthiness", "continuity", "reconstruction_mse", "fit_seconds",
            "native_gap_mean", "native_gap_p95")
COLUMNS = ["arena", "method", "family", "sensors", "projection",
           *[c for c in SUMMARY_COLUMNS if c not in ("arena", "method", "status")],
           *MEASURES, "status", "source"]
FORMATS = {**SUMMARY_FORMATS, "reconstruction_mse": ".6g"}


def chosen(jobs: list[Job], evals: int) -> list[Job]:
    """The jobs of the comparison, cut at ``evals``; where two folders hold one condition,
    the first folder's job is kept."""
    def condition(j: Job):
        if (j.arena not in ARENAS or j.dim != 2 or j.sensors not in SENSORS
                or j.family.startswith(("PPO", "IBP", "Alloc"))
                or "+" in j.method.replace("+native", "")):
            return None
        return j.arena, j.method
    return first_of_each(jobs, condition, evals)


def rows_of(jobs: list[Job], folders: list[Path]) -> list[dict]:
    # lazy: embedding.measures loads pandas, sklearn; this module does not
    from embedrl.embedding.measures import measures_for

    rows = []
    for j in sorted(jobs, key=lambda j: (j.arena, -j.sensors, j.family, j.method)):
        row = row_of(j)
        spec = RunSpec.from_config(j.config, process=False)
        emb, readings = spec.fitted_embedding(str(j.path))
        measures = measures_for(emb, readings, collect=spec.collect, physics=spec.sim,
                                sensors=spec.sensors)
        row.update(family=j.family, sensors=j.sensors,
                   projection=j.config.get("embedding", {}).get("projection", "line"),
                   source=source_of(j, folders), **measures)
        rows.append(row)
    return rows


NATIVE_COLUMNS = ["arena", "method", "runs_line", "runs_native", "evaluations",
                  "line_mean", "line_boot_low", "line_boot_high", "native_mean",
                  "native_boot_low", "native_boot_high", "gap", "welch_low", "welch_high",
                  "p_rank", "p_holm", "prob_improvement", "pi_low", "pi_high",
                  "line_runs_full_success", "native_runs_full_success"]


def is_native(job: Job) -> bool:
    """A job of the autoencoder's own map (``+native``), paired with its line job."""
    return MethodId.parse(job.method).native


def native_pairs(jobs: list[Job]) -> list[tuple[Job, Job]]:
    """(line job, native job) of each ``+native`` job whose ``line`` job is there too."""
    def its_line(j: Job) -> tuple[str, str]:
        return j.arena, str(MethodId.parse(j.method).without("native"))

    line = {(j.arena, j.method): j for j in jobs if not is_native(j)}
    pairs = [(line[its_line(j)], j) for j in jobs if is_native(j) and its_line(j) in line]
    return sorted(pairs, key=lambda p: (p[0].arena, -p[0].sensors, p[0].method))


def native_rows(pairs: list[tuple[Job, Job]]) -> list[dict]:
    """Final fitness of each pair and native against line: the gap with Welch's interval,
    the rank test (Holm over the pairs), P(native run > line run) with its interval."""
    rows = []
    for line, native in pairs:
        row = {"arena": line.arena, "method": line.label,
               **stats.two_sets(finals_of(native), finals_of(line))}
        on = {"line": row_of(line), "native": row_of(native)}
        row["evaluations"] = min(r["evaluations"] for r in on.values())
        for side, r in on.items():
            row.update({f"runs_{side}": r["runs"], f"{side}_mean": r["final_mean"],
                        f"{side}_boot_low": r["boot_low"], f"{side}_boot_high": r["boot_high"],
                        f"{side}_runs_full_success": r["runs_full_success"]})
        rows.append(row)
    stats.holm_columns(rows, {"p_rank": "p_holm"})
    return rows


FAMILY_COLUMNS = ["family", "conditions", "runs", "final_mean", "boot_low", "boot_high",
                  "median", "iqm", "success_rate", "success_low", "success_high",
                  "runs_full_success", "ert", "ert_low", "ert_high", "against", "gap",
                  "welch_low", "welch_high", "p_rank", "p_holm", "prob_improvement", "pi_low",
                  "pi_high"]
# the contrasts: each family pooled against one family (any of the jobs'), and each native
# map against the translation of the same condition
ACCEPTS = {"family": None, "projection": ("line",)}
DEFAULT = (Against("family", "Isomap"), Against("projection", "line"))


def family_rows(jobs: list[Job], reference: str | None = "Isomap") -> list[dict]:
    """Each family's runs pooled over its conditions, and against ``reference``'s pooled
    runs (None: no contrast)."""
    pooled = {}
    for family in sorted({j.family for j in jobs}):
        mine = [j for j in jobs if j.family == family]
        times = [time_to_full(j) for j in mine]
        finals = np.concatenate([finals_of(j) for j in mine])
        reached = np.concatenate([t[1] for t in times])
        pooled[family] = (len(mine), finals, np.concatenate([t[0] for t in times]), reached)
    rows = []
    for family, (n, finals, spent, reached) in pooled.items():
        row = {"family": family, "conditions": n, **describe(finals, spent, reached),
               "runs_full_success": f"{int(reached.sum())}/{reached.size}"}
        if family != reference and reference in pooled:
            row.update(against=reference, **stats.two_sets(finals, pooled[reference][1]))
        rows.append(row)
    stats.holm_columns(rows, {"p_rank": "p_holm"})
    return rows


def family_markdown(rows: list[dict], reference: str | None = "Isomap") -> str:
    head = ["family", "conditions", "runs", "final fitness, mean (bootstrap 95%)", "median",
            "runs at 5/5 (Wilson 95%)", "ERT to 5/5", f"P(> {reference or 'none'}) (95%)",
            "rank p (Holm)"]
    return tables.markdown(head, [[
        r["family"], str(r["conditions"]), str(r["runs"]),
        tables.interval(r["final_mean"], r["boot_low"], r["boot_high"]),
        tables.num(r["median"]), success_text(r), ert_text(r),
        tables.interval(r.get("prob_improvement"), r.get("pi_low"), r.get("pi_high"), ".2f"),
        tables.pvalue(r.get("p_holm"))] for r in rows])


CORRELATION_COLUMNS = ["measure", "left_out", "conditions", "spearman", "p"]


def correlation_rows(rows: list[dict]) -> list[dict]:
    """Spearman's rank correlation of final fitness with each measure: over every condition
    (``left_out`` empty), then without each family's conditions in turn."""
    out = []
    for measure in ("trustworthiness", "continuity"):
        for left_out in [None, *sorted({r["family"] for r in rows})]:
            mine = [r for r in rows if r["family"] != left_out and r[measure] is not None
                    and not math.isnan(r[measure])]
            if len(mine) < 3:
                continue
            rho = scipy_stats.spearmanr([r[measure] for r in mine],
                                        [r["final_mean"] for r in mine])
            out.append({"measure": measure, "left_out": left_out, "conditions": len(mine),
                        "spearman": float(rho.statistic), "p": float(rho.pvalue)})
    return out


def native_markdown(rows: list[dict]) -> str:
    head = ["arena", "method", "evals", "line (bootstrap 95%)", "native (bootstrap 95%)",
            "native - line (Welch 95%)", "P(native > line) (95%)", "rank p (Holm)",
            "runs with 5/5 (line, native)"]
    return tables.markdown(head, [[
        r["arena"], r["method"], str(r["evaluations"]),
        tables.interval(r["line_mean"], r["line_boot_low"], r["line_boot_high"]),
        tables.interval(r["native_mean"], r["native_boot_low"], r["native_boot_high"]),
        tables.interval(r["gap"], r["welch_low"], r["welch_high"], "+.3f"),
        tables.interval(r["prob_improvement"], r["pi_low"], r["pi_high"], ".2f"),
        tables.pvalue(r["p_holm"]),
        f"{r['line_runs_full_success']}, {r['native_runs_full_success']}"] for r in rows])


def native_figure(pairs: list[tuple[Job, Job]]):
    """Best so far of each pair: the translation solid, the native map dashed."""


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
    axes[0][0].set_ylabel("best fitness so far, mean of runs (bootstrap 95 %)")
    fig.suptitle("The encoder itself (native) against the paper's translation (line)",
                 fontsize=10)
    fig.tight_layout()
    return fig


def to_markdown(rows: list[dict]) -> str:
    head = ["arena", "method", "runs", "evals", "final fitness, mean (bootstrap 95%)",
            "median", "runs at 5/5 (Wilson 95%)", "ERT to 5/5", "trustworthiness",
            "continuity", "reconstruction MSE", "fit (s)", "native vs line (mean)"]
    return tables.markdown(head, [[
        r["arena"], r["method"], str(r["runs"]), str(r["evaluations"]),
        tables.interval(r["final_mean"], r["boot_low"], r["boot_high"]),
        tables.num(r["median"]), success_text(r), ert_text(r),
        tables.num(r["trustworthiness"]), tables.num(r["continuity"]),
        tables.num(r["reconstruction_mse"], ".2e"), tables.num(r["fit_seconds"], ".1f"),
        tables.num(r["native_gap_mean"])] for r in rows])


def scatter_figure(rows: list[dict]):
    """Final fitness (mean, 95 % interval) against trustworthiness, a point per condition."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), sharey=True)
    families = sorted({r["family"] for r in rows})
    colors = {f: plt.cm.tab10(i % 10) for i, f in enumerate(families)}
    for ax, measure in zip(axes, ("trustworthiness", "continuity"), strict=True):
        for r in rows:
            marker = "o" if r["arena"] == "one_obstacle" else "s"
            face = colors[r["family"]] if r["sensors"] == 72 else "white"
            low, high = r["final_mean"] - r["boot_low"], r["boot_high"] - r["final_mean"]
            ax.errorbar(r[measure], r["final_mean"], yerr=[[low], [high]],
                        fmt=marker, color=colors[r["family"]], mfc=face, ms=7, capsize=2)
        rho = scipy_stats.spearmanr([r[measure] for r in rows], [r["final_mean"] for r in rows])
        ax.set_title(f"Spearman's rank correlation {rho.statistic:+.2f} (p = "
                     f"{rho.pvalue:.2g}) over {len(rows)} conditions", fontsize=9)
        ax.set_xlabel(f"{measure} of the fit (k = 10)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("final best fitness, mean of runs (bootstrap 95 %)")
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


def main(argv: list[str]) -> None:
    args = comparison_args(argv, "embeddings", __doc__, accepts=ACCEPTS, default=DEFAULT)
    contrasts = {a.key: a.value for a in contrasts_of(args)}
    jobs = chosen([j for f in args.folders for j in find_jobs(f)], args.evals)
    if not jobs:
        raise UserError(f"no job reducing 72 or 24 sonars to 2 dims in {', '.join(ARENAS)} "
                        f"under {' '.join(map(str, args.folders))}")
    reference, families = contrasts.get("family"), sorted({j.family for j in jobs})
    if reference is not None and reference not in families:
        raise UserError(f"--against family={reference}: the jobs' families are "
                        f"{', '.join(families)}")

    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    pairs = native_pairs(jobs) if "projection" in contrasts else []
    jobs = [j for j in jobs if not is_native(j)]
    rows = rows_of(jobs, list(args.folders))
    (out / "summary.csv").write_text(tables.write_csv(rows, COLUMNS, FORMATS))
    table = to_markdown(rows)
    (out / "summary.md").write_text(table)
    for arena in sorted({j.arena for j in jobs}):
        save(arena_figure(arena, jobs, max_columns=4), out / f"curves_{arena}.png")
    save(scatter_figure(rows), out / "fitness_vs_trustworthiness.png")
    pooled = family_rows(jobs, reference)
    (out / "families.csv").write_text(tables.write_csv(pooled, FAMILY_COLUMNS, {
        **SUMMARY_FORMATS, "p_rank": ".4g", "p_holm": ".4g"}))
    (out / "families.md").write_text(family_markdown(pooled, reference))
    (out / "correlation.csv").write_text(tables.write_csv(
        correlation_rows(rows), CORRELATION_COLUMNS, {"p": ".4g"}))
    # lazy: report.embedding_plot loads numba; this module does not
    from embedrl.report.embedding_plot import embedding_pictures
    embedding_pictures(jobs, out / "embeddings")
    if pairs:
        native = native_rows(pairs)
        (out / "native.csv").write_text(tables.write_csv(native, NATIVE_COLUMNS, {
            "p_rank": ".4g", "p_holm": ".4g"}))
        (out / "native.md").write_text(native_markdown(native))
        save(native_figure(pairs), out / "native_vs_line.png")
    print(f"wrote {out}: {len(rows)} conditions"
          + (f", {len(pairs)} native pairs" if pairs else ""))


if __name__ == "__main__":
    sys.exit(run_cli(main))
