"""``python -m embedrl.report.robustness ROWS.csv --out docs/robustness --stem grid``: the
tables and figure of sonar faults drawn again from the rows ``python -m embedrl.evaluate``
wrote (``robustness.csv``, or a committed copy), without evaluating anything.

Writes, for each fault kind in the rows (or ``--kind``), ``<stem>_<kind>.md`` and
``<stem>_<kind>_summary.csv`` (per arena, method and level: the runs' mean fitness with its
bootstrap 95 % interval, the median, the share kept and the level at which the mean halves),
``<stem>_<kind>.png``, and where methods have variants (``Isomap.72.2+noise0.05``),
``<stem>_<kind>_contrasts.csv`` / ``.md``: each against its base at every level
(``--against method=base``, the one contrast, the default), with Welch's
interval, the rank test with Holm's adjustment over the file, the probability of
improvement).  ``--stem`` alone (no kind) where the rows hold one kind.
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
from embedrl.report.select import Against, against_option
from embedrl.runs import read_robustness_rows

# the contrast: each variant (evolved under faults) against its base, at the same level
ACCEPTS = {"method": ("base",)}
DEFAULT = (Against("method", "base"),)


def summarise(rows: list[dict]) -> dict[tuple[str, str, float], dict]:
    """(arena, method, level) -> the runs' fitness at that level: ``mean``, its percentile
    bootstrap 95 % interval (``boot_low``, ``boot_high``), ``median``, ``runs`` and the
    values themselves (``fitness``, in run order)."""
    groups: dict = {}
    for r in sorted(rows, key=lambda r: r["run"]):
        groups.setdefault((r["arena"], r["method"], r["level"]), []).append(r["fitness"])
    out = {}
    for k, values in groups.items():
        v = np.asarray(values)
        low, high = stats.boot_mean_ci(v)
        out[k] = {"mean": float(v.mean()), "boot_low": low, "boot_high": high,
                  "median": float(np.median(v)), "runs": len(v), "fitness": v}
    return out


def half_level(levels, means) -> float | None:
    """The level at which the mean fitness first falls to half its value at the lowest
    level (linear between measured levels); None if it never does."""
    half = means[0] / 2
    for (l0, m0), (l1, m1) in zip(zip(levels, means, strict=True),
                                  zip(levels[1:], means[1:], strict=True), strict=False):
        if m1 <= half < m0 or (m1 <= half and m0 <= half):
            return l0 if m0 <= half else l0 + (l1 - l0) * (m0 - half) / (m0 - m1)
    return None


SUMMARY_COLUMNS = ["arena", "method", "kind", "level", "runs", "mean", "boot_low", "boot_high",
                   "median", "kept", "half_at"]
CONTRAST_COLUMNS = ["arena", "method", "against", "kind", "level", "runs", "against_runs",
                    "gap", "welch_low", "welch_high", "p_rank", "p_holm", "prob_improvement",
                    "pi_low", "pi_high"]
P_FORMATS = {"p_rank": ".4g", "p_holm": ".4g", "half_at": ".4g"}


def summary_rows(rows: list[dict], kind: str) -> list[dict]:
    """Per arena, method and level: the runs' mean fitness with its bootstrap interval, the
    median, the share of the mean at the lowest level it keeps (``kept``) and the level at
    which the mean falls to half that (``half_at``, on the method's first row; missing
    where it does not by the highest level)."""
    table = summarise(rows)
    levels = sorted({lv for _, _, lv in table})
    out = []
    for arena, method in sorted({(a, m) for a, m, _ in table}):
        mine = [(lv, table[(arena, method, lv)]) for lv in levels if (arena, method, lv) in table]
        means = [t["mean"] for _, t in mine]
        whole = len(mine) == len(levels) and means[0] > 0
        half = half_level(levels, means) if whole else None
        for i, (lv, t) in enumerate(mine):
            out.append({"arena": arena, "method": method, "kind": kind, "level": lv,
                        "runs": t["runs"], "mean": t["mean"], "boot_low": t["boot_low"],
                        "boot_high": t["boot_high"], "median": t["median"],
                        "kept": t["mean"] / means[0] if means[0] > 0 else None,
                        "half_at": half if i == 0 else None})
    return out


def contrast_rows(rows: list[dict], kind: str) -> list[dict]:
    """Each method with a variant in its name (``IBP.72+noise0.05``) against its base
    (``IBP.72``) at each level where both have runs: the gap with Welch's interval, the
    rank test (Holm over the rows), P(variant run > base run) with its interval."""
    table = summarise(rows)
    out = []
    for (arena, method, level), t in sorted(table.items()):
        paired = MethodId.parse(method).against("base")
        base = str(paired)
        if paired is None or (arena, base, level) not in table:
            continue
        ref = table[(arena, base, level)]
        out.append({"arena": arena, "method": method, "against": base, "kind": kind,
                    "level": level, "runs": t["runs"], "against_runs": ref["runs"],
                    **stats.two_sets(t["fitness"], ref["fitness"])})
    stats.holm_columns(out, {"p_rank": "p_holm"})
    return out


def summary_table(rows: list[dict], kind: str) -> str:
    """Markdown: per arena and method, the mean fitness over runs (bootstrap 95 % interval)
    at each level, and the level at which it falls to half its value at the lowest level."""
    summary = summary_rows(rows, kind)
    levels = sorted({r["level"] for r in summary})
    head = ["arena", "method"] + [f"{kind} {lv:g}" for lv in levels] + ["half at"]
    cells = []
    for arena, method in sorted({(r["arena"], r["method"]) for r in summary}):
        mine = {r["level"]: r for r in summary if (r["arena"], r["method"]) == (arena, method)}
        first = mine[min(mine)]
        cells.append([arena, method] + [
            tables.interval(mine[lv]["mean"], mine[lv]["boot_low"], mine[lv]["boot_high"])
            if lv in mine else tables.MISSING_MD for lv in levels]
            + [tables.num(first["half_at"], ".3g")])
    return tables.markdown(head, cells)


def contrast_table(contrasts: list[dict], kind: str) -> str:
    """``contrast_rows``' rows as markdown."""
    return tables.markdown(
        ["arena", "method", "against", f"{kind}", "difference (Welch 95%)",
         "P(method > against) (95%)", "rank p (Holm)"],
        [[r["arena"], r["method"], r["against"], f"{r['level']:g}",
          tables.interval(r["gap"], r["welch_low"], r["welch_high"], "+.3f"),
          tables.interval(r["prob_improvement"], r["pi_low"], r["pi_high"], ".2f"),
          tables.pvalue(r["p_holm"])] for r in contrasts])


def write_reports(rows: list[dict], kind: str, folder: Path, stem: str) -> list[Path]:
    """``<stem>.md`` / ``<stem>_summary.csv`` (the summary), ``<stem>.png`` (the figure) and,
    where methods have variants, ``<stem>_contrasts.csv`` / ``.md``, into ``folder``."""
    these = [r for r in rows if r["kind"] == kind]
    if not these:
        raise UserError(f"no row of faults={kind} to report")
    written = [folder / f"{stem}.png", folder / f"{stem}.md", folder / f"{stem}_summary.csv"]
    save(robustness_figure(these, kind), written[0])
    written[1].write_text(summary_table(these, kind))
    written[2].write_text(tables.write_csv(summary_rows(these, kind), SUMMARY_COLUMNS,
                                           P_FORMATS))
    contrasts = contrast_rows(these, kind)
    if contrasts:
        written += [folder / f"{stem}_contrasts.csv", folder / f"{stem}_contrasts.md"]
        written[3].write_text(tables.write_csv(contrasts, CONTRAST_COLUMNS, P_FORMATS))
        written[4].write_text(contrast_table(contrasts, kind))
    return written


def robustness_figure(rows: list[dict], kind: str):
    """Fitness against level, a line per method with its bootstrap 95 % band, a panel per
    arena; with
    more than eight methods, a row of panels per family (IBP, Isomap, ...) keeps it legible."""
    table = summarise(rows)
    arenas = sorted({a for a, _, _ in table})
    methods = sorted({m for _, m, _ in table})
    family = (lambda m: m.split(".")[0]) if len(methods) > 8 else (lambda m: "")  # noqa: E731
    families = sorted({family(m) for m in methods})
    fig, axes = plt.subplots(len(families), len(arenas), squeeze=False, sharey=True,
                             figsize=(6.5 * len(arenas), 4.6 * len(families)))
    label = {"noise": "noise sigma (m)", "dead": "dead sonars (probability or k)",
             "stuck": "stuck sonars (probability or k)", "dropout": "dropout probability",
             "none": "no faults"}[kind]
    for row, fam in zip(axes, families, strict=True):
        for ax, arena in zip(row, arenas, strict=True):
            these = [m for m in methods if family(m) == fam]
            colours = plt.get_cmap("tab10" if len(these) <= 10 else "tab20").colors
            for i, method in enumerate(these):
                colour = colours[i % len(colours)]
                pts = sorted((lv, table[(a, m, lv)]["mean"], table[(a, m, lv)]["boot_low"],
                              table[(a, m, lv)]["boot_high"]) for a, m, lv in table
                             if a == arena and m == method)
                if not pts:
                    continue
                x, y, lo, hi = (np.array(c) for c in zip(*pts, strict=True))
                ax.plot(x, y, marker="o", ms=3, label=method, color=colour)
                ax.fill_between(x, lo, hi, color=colour, alpha=0.12)
            ax.set_title(f"{arena}: {fam + ' ' if fam else ''}best genomes under {kind}")
            ax.set_xlabel(label)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, ncol=2, loc="best")
        row[0].set_ylabel("fitness (mean over runs, bootstrap 95 % band)")
    fig.tight_layout()
    return fig


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(prog="python -m embedrl.report.robustness", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rows", type=Path, help="a robustness.csv")
    ap.add_argument("--out", type=Path, help="where to write (default: beside the rows)")
    ap.add_argument("--stem", default="robustness", help="the files' names begin with it")
    ap.add_argument("--kind", help="one fault kind of the rows (default: each)")
    against_option(ap, ACCEPTS, DEFAULT)
    args = ap.parse_args(argv)
    if not args.rows.is_file():
        raise UserError(f"{args.rows} is not a file: give a robustness.csv written by "
                        "python -m embedrl.evaluate")
    rows = read_robustness_rows(args.rows)
    kinds = sorted({r["kind"] for r in rows})
    if args.kind is not None and args.kind not in kinds:
        raise UserError(f"--kind {args.kind}: the rows hold {', '.join(kinds) or 'none'}")
    out = args.out or args.rows.parent
    out.mkdir(parents=True, exist_ok=True)
    chosen = [args.kind] if args.kind else kinds
    for kind in chosen:
        stem = args.stem if len(chosen) == 1 and args.kind is None and len(kinds) == 1 \
            else f"{args.stem}_{kind}"
        written = write_reports(rows, kind, out, stem)
        print("wrote " + ", ".join(str(p) for p in written))


if __name__ == "__main__":
    sys.exit(run_cli(main))
