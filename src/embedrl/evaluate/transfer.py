"""Best genomes in worlds they never saw: ``transfer.csv`` and its figure.

``python -m embedrl.evaluate FOLDER worlds=generated worlds.count=100 worlds.seed=0``
evaluates each finished run's best genome below FOLDER, on the loop and engine it evolved
on (a run that refitted its embedding online, with the embedding it left: its
checkpoint's), in ``worlds.count`` generated worlds (``sim/generate.py``;
``worlds.obstacles`` blocks, default the YAML's 2) whose seeds no training draws
(``generate.held_out_seeds``: training streams draw below 2**30, these lie above).
Writes into FOLDER:

- ``transfer_runs.csv``: a row per run and world (fitness summed over the starts, goals,
  bumps and time-outs of the starts), written after each job: a stopped call loses at most
  the job it was in, and a call again skips the jobs it holds for the same worlds;
- ``transfer.csv``: per trained arena and method, the runs, worlds, the mean over runs of a
  run's mean fitness over the worlds with its percentile bootstrap 95 % interval (runs are
  the independent units), the median, the shares of episodes reaching the goal, bumping
  and timing out, the runs' best fitness in the arena they were trained in and the worlds
  it sums (``arena.per_generation``, else 1);
- ``transfer_contrasts.csv``: each reduction against IBP over the same sonars and each
  variant (``Isomap.72.2+align``) against its base, in the same trained arena, and with
  ``against=ARENA`` each method trained elsewhere against itself trained in ARENA (the gap
  of the means with its percentile bootstrap interval and Welch's, Mann-Whitney's rank test
  with Holm over the file's rows, the probability of improvement);
- ``transfer.png``: the means with their intervals, a panel per trained arena;
- ``transfer.md``: the summary and the contrasts as markdown tables.
"""

from __future__ import annotations

import csv
import dataclasses
import sys
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from embedrl.cache import atomic_write_bytes
from embedrl.config import UserError, integer_option
from embedrl.evolution.rebuild import best_genomes, condition_of, run_embeddings
from embedrl.names import MethodId
from embedrl.report import stats, tables
from embedrl.sim import Arena
from embedrl.sim.generate import held_out_seeds

RUN_COLUMNS = ["method", "arena", "run", "worlds_seed", "world", "obstacles", "fitness", "goals",
               "bumps", "timeouts", "starts", "trained_fitness"]
COLUMNS = ["arena", "method", "runs", "worlds", "obstacles", "mean", "boot_low", "boot_high",
           "median", "goal_share", "bump_share", "timeout_share", "trained_mean",
           "trained_worlds"]
CONTRAST_COLUMNS = ["arena", "method", "against", "against_arena", "comparison", "runs",
                    "against_runs", "gap", "boot_low", "boot_high", "welch_low", "welch_high",
                    "p_rank", "p_holm", "prob_improvement", "pi_low", "pi_high"]
P_FORMATS = {"p_rank": ".4g", "p_holm": ".4g"}


@dataclasses.dataclass(frozen=True)
class Worlds:
    """The held-out worlds of a call: ``count`` worlds of ``obstacles`` blocks from
    ``seed``'s range of held-out seeds."""

    count: int = 100
    seed: int = 0
    obstacles: int = 2

    @classmethod
    def from_options(cls, options: dict[str, str]) -> Worlds:
        if options.get("worlds") != "generated":
            raise UserError(f"worlds = {options.get('worlds')!r}: expected generated")

        def integer(key, default, low, high):
            return integer_option(options, key, default, low, high)

        return cls(count=integer("worlds.count", 100, 1, 10_000),
                   seed=integer("worlds.seed", 0, 0, 9_999),
                   obstacles=integer("worlds.obstacles", 2, 0, 12))

    def arenas(self, device: torch.device | str = "cpu"):
        """The worlds, as ``Arena``s (drawn once each; a few tens of ms a world)."""
        return [Arena.generate(int(s), obstacles=self.obstacles, device=device)
                for s in held_out_seeds(self.seed, self.count)]


def evaluate_job(job, worlds: Worlds, arenas) -> list[dict]:
    """Rows of one job: each run's best genome in each world."""
    condition = condition_of(job.path, refitted=True)
    embeddings = run_embeddings(job.path)       # online runs: each best genome its own
    trained, genomes = best_genomes(job.path)
    batch = torch.as_tensor(genomes, dtype=torch.float32, device=condition.arena.device)
    rows = []
    for w, arena in enumerate(arenas):
        here = condition.with_arena(arena)
        if embeddings is None:
            ev = here.evaluate(batch)
            fitness, reached = ev.fitness, ev.reached.cpu().numpy()
            bumped = ev.episodes.bumped.cpu().numpy()
        else:
            each = [(here if emb is None else here.with_embedding(emb)).evaluate(
                        batch[r:r + 1]) for r, emb in enumerate(embeddings)]
            fitness = torch.cat([e.fitness for e in each])
            reached = np.concatenate([e.reached.cpu().numpy() for e in each])
            bumped = np.concatenate([e.episodes.bumped.cpu().numpy() for e in each])
        S = arena.starts.shape[0]
        bumped = bumped.reshape(-1, S)
        for r in range(genomes.shape[0]):
            goals, bumps = int(reached[r].sum()), int(bumped[r].sum())
            rows.append({"method": job.method, "arena": job.arena, "run": r,
                         "worlds_seed": worlds.seed, "world": w, "obstacles": worlds.obstacles,
                         "fitness": float(fitness[r]), "goals": goals, "bumps": bumps,
                         "timeouts": S - goals - bumps, "starts": S,
                         "trained_fitness": float(trained[r])})
    return rows


def evaluate_folder(folder: Path, options: dict[str, str]) -> list[Path]:
    """Every finished job below ``folder`` in the held-out worlds; returns the files written."""

    # lazy: evaluate.robustness loads matplotlib, numba, scipy; this module does not
    from embedrl.evaluate.robustness import finished_jobs
    if not folder.is_dir():
        raise UserError(f"{folder} is not a folder: give a run folder, a sweep folder or "
                        "results/paper")
    worlds = Worlds.from_options(options)
    jobs = finished_jobs(folder, {k: v for k, v in options.items() if k in ("methods", "arenas")})
    path = folder / "transfer_runs.csv"
    rows = read_rows(path)
    done = {(r["method"], r["arena"]) for r in rows if _same_worlds(r, worlds)}
    todo = [j for j in jobs if (j.method, j.arena) not in done]
    arenas = worlds.arenas() if todo else []
    for job in tqdm(todo, desc=f"{worlds.count} held-out worlds", unit="job",
                    disable=not sys.stderr.isatty()):
        rows = [r for r in rows if not ((r["method"], r["arena"]) == (job.method, job.arena)
                                        and _same_worlds(r, worlds))]
        rows += evaluate_job(job, worlds, arenas)
        _write(path, sorted(rows, key=lambda r: (r["arena"], r["method"], r["worlds_seed"],
                                                 r["run"], r["world"])), RUN_COLUMNS)
    these = [r for r in rows if _same_worlds(r, worlds)
             and (r["method"], r["arena"]) in {(j.method, j.arena) for j in jobs}]
    # lazy: report.summary loads matplotlib, scipy; this module does not
    from embedrl.report.summary import worlds_of
    trained_worlds = {j.arena: worlds_of(j) for j in jobs}
    return [path, *write_reports(these, folder, against=options.get("against"),
                                 trained_worlds=trained_worlds)]


def _same_worlds(row: dict, worlds: Worlds) -> bool:
    return (row["worlds_seed"], row["obstacles"]) == (worlds.seed, worlds.obstacles) \
        and row["world"] < worlds.count


def read_rows(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    ints = {"run", "worlds_seed", "world", "obstacles", "goals", "bumps", "timeouts", "starts"}
    with open(path, newline="") as f:
        return [{k: int(v) if k in ints else v if k in ("method", "arena") else float(v)
                 for k, v in r.items()} for r in csv.DictReader(f)]


def _write(path: Path, rows: list[dict], columns: list[str]) -> None:
    lines = [",".join(columns)] + [",".join(repr(r[c]) if isinstance(r[c], float) else str(r[c])
                                            for c in columns) for r in rows]
    atomic_write_bytes(path, ("\n".join(lines) + "\n").encode())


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
        for other, rule in ((ibp_of(method), "against the raw sonars"),
                            (str(MethodId.parse(method).base)
                             if MethodId.parse(method).variants else None,
                             "against its base")):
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
    # lazy: report.draw loads matplotlib; this module does not
    from embedrl.report.draw import save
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
    # lazy: matplotlib, loaded only here
    import matplotlib.pyplot as plt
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
