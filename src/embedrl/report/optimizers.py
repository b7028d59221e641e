"""``python -m embedrl.report.optimizers results/optimizers results/paper --out docs/optimizers``:
is IBP.72's lag behind Isomap.72.2 its inputs', or full-covariance CMA-ES's in 365 numbers?

The jobs of IBP.72, IBP.24, IBP.6 and Isomap.72.2 in the obstacle arenas, under every
optimizer of the ``es`` group (``es=cma``'s are the paper grid's), each cut at the same
budget (``--evals``, default 250: the generation that reaches it).  Writes:

- ``curves_<arena>.png``: best so far against evaluations, a panel per input, a line per
  optimizer (mean of the runs, bootstrap 95 % band);
- ``summary.csv`` / ``summary.md``: the summary's columns (``report/summary.py``), and the
  contrasts (``--against``; default both), each with the gap of the means and Welch's
  interval, the rank test, the probability of improvement with its interval, and Holm's
  adjustment over the file's rank tests of that contrast, its columns named by its reference:
  ``input=Isomap.72.2`` gives ``*_isomap``, each input against Isomap.72.2 under the same
  optimizer (``gap_to_isomap``, ...), and ``es=cma`` gives ``*_cma``, the input under each
  optimizer against the same input under ``cma`` (``gap_to_cma``, ...);
- ``gap.png``: final fitness per optimizer, a point per input (mean, bootstrap 95 %): does
  any optimizer bring IBP.72 up to Isomap.72.2?
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib.pyplot as plt

from embedrl.config import UserError, run_cli
from embedrl.evolution.optimizers import KINDS, es_kind
from embedrl.names import MethodId
from embedrl.report import stats, tables
from embedrl.report.curves import curve
from embedrl.report.draw import save
from embedrl.report.select import Against, comparison_args, contrasts_of, first_of_each, source_of
from embedrl.report.summary import COLUMNS as SUMMARY_COLUMNS
from embedrl.report.summary import FORMATS as SUMMARY_FORMATS
from embedrl.report.summary import ert_text, finals_of, row_of, success_text
from embedrl.runs import Job, find_jobs

ARENAS = ("one_obstacle", "two_obstacles")
INPUTS = ("IBP.72", "IBP.24", "IBP.6", "Isomap.72.2")
# the contrasts: each input against one input under the same optimizer, and each optimizer
# against one optimizer on the same input
ACCEPTS = {"input": INPUTS, "es": KINDS}
DEFAULT = (Against("input", "Isomap.72.2"), Against("es", "cma"))
COMPARED = ("gap_to", "welch_low", "welch_high", "p_rank", "p_holm", "prob_improvement",
            "pi_low", "pi_high")


def columns(contrasts: tuple[Against, ...]) -> list[str]:
    return ["arena", "input", "es", *[c for c in SUMMARY_COLUMNS if c not in ("arena", "status")],
            *[f"{c}_{a.short}" for a in contrasts for c in COMPARED], "status", "source"]


def formats(contrasts: tuple[Against, ...]) -> dict:
    return {**SUMMARY_FORMATS, **{f"p_{k}_{a.short}": ".4g" for a in contrasts
                                  for k in ("rank", "holm")}}

INPUT_COLORS = {"IBP.72": "tab:blue", "IBP.24": "tab:orange", "IBP.6": "tab:red",
                "Isomap.72.2": "tab:green"}
ES_COLORS = {k: f"C{i}" for i, k in enumerate(KINDS)}


def input_and_es(job: Job) -> tuple[str, str] | None:
    """(input, optimizer) of a job of the comparison; None for any other job (an online
    refit, faults, a native map: its name says more than the optimizer)."""
    es = es_kind(job.config.get("es"))
    m = MethodId.parse(job.method)
    base, rest = str(m.base), "+".join(m.variants)
    if job.arena not in ARENAS or base not in INPUTS or rest != ("" if es == "cma" else es):
        return None
    return base, es


def chosen(jobs: list[Job], evals: int) -> list[tuple[str, str, Job]]:
    """(input, es, job cut at ``evals``) of the comparison; where two folders hold one
    condition, the first folder's job is kept."""
    def condition(j: Job):
        key = input_and_es(j)
        return None if key is None else (j.arena, *key)
    return [(*input_and_es(j), j) for j in first_of_each(jobs, condition, evals)]


def rows_of(picked, folders: list[Path], contrasts: tuple[Against, ...] = DEFAULT) -> list[dict]:
    """A row per (arena, input, es) of ``picked``, with each contrast's columns."""
    rows, finals = [], {}
    for inp, es, j in picked:
        rows.append({**row_of(j), "input": inp, "es": es, "source": source_of(j, folders)})
        finals[(j.arena, inp, es)] = finals_of(j)
    for r in rows:
        mine = finals[(r["arena"], r["input"], r["es"])]
        for against in contrasts:
            other = {**r, against.key: against.value}       # the same but in against.key
            ref = finals.get((r["arena"], other["input"], other["es"]))
            same = r[against.key] == against.value          # itself: nothing to compare
            result = {} if ref is None or same else stats.two_sets(mine, ref)
            result["gap_to"] = result.pop("gap", None)
            for c in COMPARED:
                r[f"{c}_{against.short}"] = result.get(c)
    for against in contrasts:      # a family each; the page's one is holm.csv (pages/)
        stats.holm_columns(rows, {f"p_rank_{against.short}": f"p_holm_{against.short}"})
    order = {k: i for i, k in enumerate(KINDS)}
    return sorted(rows, key=lambda r: (r["arena"], INPUTS.index(r["input"]), order[r["es"]]))


def _gap_text(r: dict, against: Against) -> str:
    name = against.short
    if r[f"gap_to_{name}"] is None:
        return "(the reference)" if r[against.key] == against.value else tables.MISSING_MD
    pi = [r[f"{c}_{name}"] for c in ("prob_improvement", "pi_low", "pi_high")]
    return f"{tables.interval(*pi, '.2f')}; p {tables.pvalue(r[f'p_holm_{name}'])}"


def to_markdown(rows: list[dict], contrasts: tuple[Against, ...] = DEFAULT) -> str:
    heads = {"input": "P(> {}, same es); rank p (Holm)", "es": "P(> same input, {}); rank p (Holm)"}
    head = ["arena", "input", "es", "runs", "evals", "final fitness, mean (bootstrap 95%)",
            "median", "runs at 5/5 (Wilson 95%)", "ERT to 5/5",
            *[heads[a.key].format(a.value) for a in contrasts]]
    return tables.markdown(head, [[
        r["arena"], r["input"], r["es"], str(r["runs"]), str(r["evaluations"]),
        tables.interval(r["final_mean"], r["boot_low"], r["boot_high"]),
        tables.num(r["median"]), success_text(r), ert_text(r),
        *[_gap_text(r, a) for a in contrasts]] for r in rows])


def curves_figure(arena: str, picked):

    fig, axes = plt.subplots(1, len(INPUTS), figsize=(4.2 * len(INPUTS), 3.4), sharey=True)
    for ax, inp in zip(axes, INPUTS, strict=True):
        for _, es, j in sorted((p for p in picked if p[2].arena == arena and p[0] == inp),
                               key=lambda p: KINDS.index(p[1])):
            x, m, lo, hi = curve(j)
            ax.plot(x, m, color=ES_COLORS[es], linewidth=1.5, label=f"{es} ({len(j.metrics)})")
            ax.fill_between(x, lo, hi, color=ES_COLORS[es], alpha=0.12, linewidth=0)
        ax.set_title(inp, fontsize=9)
        ax.set_xlabel("fitness evaluations", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7, loc="lower right")
        else:
            ax.text(0.5, 0.5, "no runs yet", ha="center", va="center", transform=ax.transAxes,
                    color="0.5")
    axes[0].set_ylabel("best fitness so far (mean, bootstrap 95 % band)", fontsize=8)
    fig.suptitle(f"'{arena}': each input under each optimizer", fontsize=10)
    fig.tight_layout()
    return fig


def gap_figure(rows: list[dict]):
    arenas = [a for a in ARENAS if any(r["arena"] == a for r in rows)]
    fig, axes = plt.subplots(1, len(arenas), figsize=(6.5 * len(arenas), 4), sharey=True,
                             squeeze=False)
    for ax, arena in zip(axes[0], arenas, strict=True):
        for i, inp in enumerate(INPUTS):
            mine = [r for r in rows if r["arena"] == arena and r["input"] == inp]
            if not mine:
                continue
            xs = [KINDS.index(r["es"]) + (i - 1.5) * 0.12 for r in mine]
            ys = [r["final_mean"] for r in mine]
            err = [[r["final_mean"] - r["boot_low"] for r in mine],
                   [r["boot_high"] - r["final_mean"] for r in mine]]
            ax.errorbar(xs, ys, yerr=err, fmt="o", color=INPUT_COLORS[inp], capsize=2,
                        ms=5, label=inp)
        ax.set_xticks(range(len(KINDS)), KINDS, fontsize=8)
        ax.set_title(arena, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("final best fitness, mean of runs (bootstrap 95 %)")
    axes[0][-1].legend(fontsize=8)
    fig.suptitle("Does another optimizer bring the raw sonars (IBP.72) up to Isomap.72.2?",
                 fontsize=10)
    fig.tight_layout()
    return fig


def main(argv: list[str]) -> None:
    args = comparison_args(argv, "optimizers", __doc__, accepts=ACCEPTS, default=DEFAULT)
    contrasts = contrasts_of(args)
    picked = chosen([j for f in args.folders for j in find_jobs(f)], args.evals)
    if not picked:
        raise UserError(f"no job of {', '.join(INPUTS)} in {', '.join(ARENAS)} under "
                        f"{' '.join(map(str, args.folders))}")
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    rows = rows_of(picked, list(args.folders), contrasts)
    (out / "summary.csv").write_text(tables.write_csv(rows, columns(contrasts),
                                                      formats(contrasts)))
    (out / "summary.md").write_text(to_markdown(rows, contrasts))
    for arena in sorted({j.arena for _, _, j in picked}):
        save(curves_figure(arena, picked), out / f"curves_{arena}.png")
    save(gap_figure(rows), out / "gap.png")
    print(f"wrote {out}: {len(rows)} conditions")


if __name__ == "__main__":
    sys.exit(run_cli(main))
