"""Best genomes under sonar faults: the rows of ``robustness.csv`` and its figure."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
import torch

from embedrl.config import UserError
from embedrl.sim.faults import KINDS, Faults, episode_key

COLUMNS = ["method", "arena", "run", "kind", "level", "fitness", "successes", "draws"]
# evaluation draws get generations of their own, far from any evolution's (1, 2, ...)
DRAW_GENERATION = 2 ** 30


def levels_of(options: dict[str, str]) -> tuple[str, list[Faults]]:
    """(kind, one Faults per level) from the command's options; errors name the bad value."""
    kind = options.get("faults", "none")
    if kind not in KINDS:
        raise UserError(f"faults = {kind!r}: expected one of {', '.join(KINDS)}")
    key = {"none": None, "noise": "faults.sigma", "dropout": "faults.p"}.get(kind)
    if kind in ("dead", "stuck"):
        key = "faults.k" if "faults.k" in options else "faults.p"
    if key is None:
        return kind, [Faults()]
    if key not in options:
        raise UserError(f"faults={kind} needs its levels: {key}=0,0.05,0.1 (a comma list)")
    try:
        values = [int(v) if key == "faults.k" else float(v) for v in options[key].split(",")]
    except ValueError:
        raise UserError(f"{key} = {options[key]!r}: expected a comma list of numbers") from None
    field = key.split(".")[1]
    return kind, [Faults(kind, **{field: v}) for v in values]   # a bad level: its UserError


def level_of(faults: Faults) -> float:
    if faults.kind == "noise":
        return faults.sigma
    return float(faults.k) if faults.k is not None else faults.p


def finished_jobs(folder: Path, options: dict[str, str]):
    """The job folders below ``folder`` whose runs are finished (best_genomes.csv and every
    run at its budget), filtered by ``methods`` and ``arenas``."""
    from embedrl.report.collect_runs import find_jobs
    methods = set(filter(None, options.get("methods", "").split(",")))
    arenas = set(filter(None, options.get("arenas", "").split(",")))
    jobs = [j for j in find_jobs(folder) if j.status == "finished"
            and (j.path / "best_genomes.csv").is_file()
            and (not methods or j.method in methods) and (not arenas or j.arena in arenas)]
    if not jobs:
        raise UserError(f"no finished run under {folder}" + (
            f" for methods={options['methods']}" if methods else "") + (
            f" in arenas={options['arenas']}" if arenas else "") +
            " (a run folder has config.yaml, metrics.csv and best_genomes.csv)")
    return jobs


def evaluate_job(job, levels: list[Faults], draws: int) -> list[dict]:
    """Rows of one job: each run's best genome at each level, over ``draws`` draws."""
    from embedrl.evolution.rebuild import best_genomes, condition_of
    condition = condition_of(job.path)     # sensor counts: checked by evaluate_folder
    _, genomes = best_genomes(job.path)
    runs, S = genomes.shape[0], condition.arena.starts.shape[0]
    seed = int(job.config.get("seed", 0))
    rows = []
    for faults in levels:
        n = draws if faults.active and level_of(faults) > 0 else 1   # level 0: no draw differs
        batch = torch.as_tensor(np.repeat(genomes, n, axis=0), dtype=torch.float32)
        b = torch.arange(runs * n * S)
        genome = b // S                       # run r, draw d: genome r * n + d
        keys = episode_key(seed, genome // n, DRAW_GENERATION + genome % n, 0, b % S)
        ev = condition.evaluate(batch, faults=faults, fault_keys=keys)
        fitness = ev.fitness.numpy().reshape(runs, n)
        goals = ev.reached.sum(dim=1).numpy().reshape(runs, n)
        for r in range(runs):
            rows.append({"method": job.method, "arena": job.arena, "run": r,
                         "kind": faults.kind, "level": level_of(faults),
                         "fitness": float(fitness[r].mean()),
                         "successes": float(goals[r].mean()), "draws": n})
    return rows


def evaluate_folder(folder: Path, options: dict[str, str]) -> list[Path]:
    if not folder.is_dir():
        raise UserError(f"{folder} is not a folder: give a run folder, a sweep folder or "
                        "results/paper")
    kind, levels = levels_of(options)
    try:
        draws = int(options.get("draws", 20))
        if draws < 1:
            raise ValueError
    except ValueError:
        raise UserError(f"draws = {options.get('draws')!r}: expected an integer >= 1") from None
    jobs = finished_jobs(folder, options)
    for job in jobs:                          # every sensor count checked before any work
        for faults in levels:
            sensors = int(job.config["policy"]["k"]) if job.method.startswith("Alloc.") \
                else int(job.config["sensors"])
            try:
                faults.check_sensors(sensors)
            except UserError as exc:          # which job's sonars it is too many for
                raise UserError(f"{job.method}: {exc}") from None
    from tqdm import tqdm
    rows = []
    for job in tqdm(jobs, desc=f"faults={kind}", unit="job", disable=not sys.stderr.isatty()):
        rows += evaluate_job(job, levels, draws)
    path = folder / "robustness.csv"
    merged = _merge(read_rows(path), rows)
    _write(path, merged)
    return [path, *write_reports(merged, kind, folder, f"robustness_{kind}")]


def read_rows(path: Path) -> list[dict]:
    """The rows of a ``robustness.csv`` (none where there is no file)."""
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return [{**r, "run": int(r["run"]), "level": float(r["level"]),
                 "fitness": float(r["fitness"]), "successes": float(r["successes"]),
                 "draws": int(r["draws"])} for r in csv.DictReader(f)]


def _merge(old: list[dict], new: list[dict]) -> list[dict]:
    key = lambda r: (r["method"], r["arena"], r["run"], r["kind"], r["level"])  # noqa: E731
    fresh = {key(r) for r in new}
    return sorted([r for r in old if key(r) not in fresh] + new,
                  key=lambda r: (r["arena"], r["method"], r["kind"], r["level"], r["run"]))


def _write(path: Path, rows: list[dict]) -> None:
    from embedrl.cache import atomic_write_bytes
    lines = [",".join(COLUMNS)] + [",".join(repr(r[c]) if isinstance(r[c], float) else str(r[c])
                                            for c in COLUMNS) for r in rows]
    atomic_write_bytes(path, ("\n".join(lines) + "\n").encode())


def summarise(rows: list[dict]) -> dict[tuple[str, str, float], dict]:
    """(arena, method, level) -> the runs' fitness at that level: ``mean``, its percentile
    bootstrap 95 % interval (``boot_low``, ``boot_high``), ``median``, ``runs`` and the
    values themselves (``fitness``, in run order)."""
    from embedrl.report import stats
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
    from embedrl.report import stats
    table = summarise(rows)
    out = []
    for (arena, method, level), t in sorted(table.items()):
        base = method.split("+", 1)[0]
        if base == method or (arena, base, level) not in table:
            continue
        ref = table[(arena, base, level)]
        out.append({"arena": arena, "method": method, "against": base, "kind": kind,
                    "level": level, "runs": t["runs"], "against_runs": ref["runs"],
                    **stats.two_sets(t["fitness"], ref["fitness"])})
    for row, p in zip(out, stats.holm([r["p_rank"] for r in out]), strict=True):
        row["p_holm"] = p
    return out


def summary_table(rows: list[dict], kind: str) -> str:
    """Markdown: per arena and method, the mean fitness over runs (bootstrap 95 % interval)
    at each level, and the level at which it falls to half its value at the lowest level."""
    from embedrl.report import tables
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


def contrast_table(rows: list[dict], kind: str) -> str:
    from embedrl.report import tables
    return tables.markdown(
        ["arena", "method", "against", f"{kind}", "difference (Welch 95%)",
         "P(method > against) (95%)", "rank p (Holm)"],
        [[r["arena"], r["method"], r["against"], f"{r['level']:g}",
          tables.interval(r["gap"], r["welch_low"], r["welch_high"], "+.3f"),
          tables.interval(r["prob_improvement"], r["pi_low"], r["pi_high"], ".2f"),
          tables.pvalue(r["p_holm"])] for r in contrast_rows(rows, kind)])


def write_reports(rows: list[dict], kind: str, folder: Path, stem: str) -> list[Path]:
    """``<stem>.md`` / ``<stem>_summary.csv`` (the summary), ``<stem>.png`` (the figure) and,
    where methods have variants, ``<stem>_contrasts.csv`` / ``.md``, into ``folder``."""
    from embedrl.report import tables
    from embedrl.report.draw import save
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
        written[4].write_text(contrast_table(these, kind))
    return written


def robustness_figure(rows: list[dict], kind: str):
    """Fitness against level, a line per method with its bootstrap 95 % band, a panel per
    arena; with
    more than eight methods, a row of panels per family (IBP, Isomap, ...) keeps it legible."""
    import matplotlib.pyplot as plt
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
