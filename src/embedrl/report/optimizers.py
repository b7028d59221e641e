"""``python -m embedrl.report.optimizers results/optimizers results/paper --out docs/optimizers``:
is IBP.72's lag behind Isomap.72.2 its inputs', or full-covariance CMA-ES's in 365 numbers?

The jobs of IBP.72, IBP.24, IBP.6 and Isomap.72.2 in the obstacle arenas, under every
optimizer of the ``es`` group (``es=cma``'s are the paper grid's), each cut at the same
budget (``--evals``, default 250: the generation that reaches it).  Writes:

- ``curves_<arena>.png``: best so far against evaluations, a panel per input, a line per
  optimizer (mean of the runs, 95 % band);
- ``summary.csv`` / ``summary.md``: final fitness with its 95 % interval, successes, and
  ``gap_to_isomap``: the input's final mean minus Isomap.72.2's under the same optimizer,
  with Welch's 95 % interval of that difference (``gap_ci95_low``, ``gap_ci95_high``);
- ``gap.png``: final fitness per optimizer, a point per input: does any optimizer bring
  IBP.72 up to Isomap.72.2?
"""

from __future__ import annotations

import sys
from pathlib import Path

from embedrl.cache import csv_text
from embedrl.config import UserError, run_cli
from embedrl.evolution.optimizers import KINDS, es_kind
from embedrl.report.collect_runs import Job, find_jobs
from embedrl.report.embeddings import comparison_args, cut

ARENAS = ("one_obstacle", "two_obstacles")
INPUTS = ("IBP.72", "IBP.24", "IBP.6", "Isomap.72.2")
REFERENCE = "Isomap.72.2"
COLUMNS = ["arena", "input", "es", "method", "runs", "evaluations", "final_mean", "ci95_low",
           "ci95_high", "gap_to_isomap", "gap_ci95_low", "gap_ci95_high", "success_rate",
           "runs_full_success", "evals_to_full_success_median", "status", "source"]
INPUT_COLORS = {"IBP.72": "tab:blue", "IBP.24": "tab:orange", "IBP.6": "tab:red",
                "Isomap.72.2": "tab:green"}
ES_COLORS = {k: f"C{i}" for i, k in enumerate(KINDS)}


def input_and_es(job: Job) -> tuple[str, str] | None:
    """(input, optimizer) of a job of the comparison; None for any other job (an online
    refit, faults, a native map: its name says more than the optimizer)."""
    es = es_kind(job.config.get("es"))
    base, _, rest = job.method.partition("+")
    if job.arena not in ARENAS or base not in INPUTS or rest != ("" if es == "cma" else es):
        return None
    return base, es


def chosen(jobs: list[Job], evals: int) -> list[tuple[str, str, Job]]:
    """(input, es, job cut at ``evals``) of the comparison; where two folders hold one
    condition, the first folder's job is kept."""
    out, seen = [], set()
    for j in jobs:
        key = input_and_es(j) if j.metrics else None
        if key is None or (j.arena, *key) in seen:
            continue
        seen.add((j.arena, *key))
        out.append((*key, cut(j, evals)))
    return out


def rows_of(picked, roots: list[Path]) -> list[dict]:
    from embedrl.report.summary import finals_of, gap_ci, row_of
    rows, finals = [], {}
    for inp, es, j in picked:
        root = next((r for r in roots if r in j.path.resolve().parents), j.path)
        rows.append({**row_of(j), "input": inp, "es": es, "source": str(root)})
        finals[(j.arena, inp, es)] = finals_of(j)
    for r in rows:
        ref = finals.get((r["arena"], REFERENCE, r["es"]))
        if ref is None:
            gap = ("", "", "")
        elif r["input"] == REFERENCE:          # itself: no difference, and no interval
            gap = (0.0, "", "")
        else:
            gap = gap_ci(finals[(r["arena"], r["input"], r["es"])], ref)
        r["gap_to_isomap"], r["gap_ci95_low"], r["gap_ci95_high"] = gap
    order = {k: i for i, k in enumerate(KINDS)}
    return sorted(rows, key=lambda r: (r["arena"], INPUTS.index(r["input"]), order[r["es"]]))


def _gap_text(r: dict) -> str:
    gap, lo, hi = r["gap_to_isomap"], r["gap_ci95_low"], r["gap_ci95_high"]
    if gap == "":
        return "-"
    if r["input"] == REFERENCE:
        return "(the reference)"
    return f"{gap:+.3f}" if lo == hi else f"{gap:+.3f} ({lo:+.3f} to {hi:+.3f})"


def to_markdown(rows: list[dict]) -> str:
    head = ["arena", "input", "es", "runs", "evals", "final fitness (95% CI)",
            "minus Isomap.72.2, same es (95% CI)", "success rate", "runs with 5/5"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append("| " + " | ".join([
            r["arena"], r["input"], r["es"], str(r["runs"]), str(r["evaluations"]),
            f"{r['final_mean']:.3f} ({r['ci95_low']:.3f} to {r['ci95_high']:.3f})",
            _gap_text(r), f"{r['success_rate']:.2f}",
            r["runs_full_success"]]) + " |")
    return "\n".join(lines) + "\n"


def curves_figure(arena: str, picked):
    import matplotlib.pyplot as plt

    from embedrl.report.curves import curve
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
    axes[0].set_ylabel("best fitness so far (mean, 95 % band)", fontsize=8)
    fig.suptitle(f"'{arena}': each input under each optimizer", fontsize=10)
    fig.tight_layout()
    return fig


def gap_figure(rows: list[dict]):
    import matplotlib.pyplot as plt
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
            err = [[r["final_mean"] - r["ci95_low"] for r in mine],
                   [r["ci95_high"] - r["final_mean"] for r in mine]]
            ax.errorbar(xs, ys, yerr=err, fmt="o", color=INPUT_COLORS[inp], capsize=2,
                        ms=5, label=inp)
        ax.set_xticks(range(len(KINDS)), KINDS, fontsize=8)
        ax.set_title(arena, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("final best fitness, mean of runs (95 % CI)")
    axes[0][-1].legend(fontsize=8)
    fig.suptitle("Does another optimizer bring the raw sonars (IBP.72) up to Isomap.72.2?",
                 fontsize=10)
    fig.tight_layout()
    return fig


def main(argv: list[str]) -> None:
    args = comparison_args(argv, "optimizers", __doc__)
    picked = chosen([j for f in args.folders for j in find_jobs(f)], args.evals)
    if not picked:
        raise UserError(f"no job of {', '.join(INPUTS)} in {', '.join(ARENAS)} under "
                        f"{' '.join(map(str, args.folders))}")
    from embedrl.report.draw import save
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    rows = rows_of(picked, [f.resolve() for f in args.folders])
    (out / "summary.csv").write_text(csv_text(
        [{k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()} for r in rows],
        COLUMNS))
    (out / "summary.md").write_text(to_markdown(rows))
    for arena in sorted({j.arena for _, _, j in picked}):
        save(curves_figure(arena, picked), out / f"curves_{arena}.png")
    save(gap_figure(rows), out / "gap.png")
    print(f"wrote {out}: {len(rows)} conditions")


if __name__ == "__main__":
    sys.exit(run_cli(main))
