"""Best genomes in worlds they never saw: the rows of ``transfer_runs.csv``.

``python -m embedrl.evaluate FOLDER worlds=generated worlds.count=100 worlds.seed=0``
evaluates each finished run's best genome below FOLDER, on the loop and engine it evolved
on (a run that refitted its embedding online, with the embedding it left: its
checkpoint's), in ``worlds.count`` generated worlds (``sim/generate.py``;
``worlds.obstacles`` blocks, default the YAML's 2) whose seeds no training draws
(``generate.held_out_seeds``: training streams draw below 2**30, these lie above).
Writes into FOLDER ``transfer_runs.csv``: a row per run and world (fitness summed over the
starts, goals, bumps and time-outs of the starts), written after each job: a stopped call
loses at most the job it was in, and a call again skips the jobs it holds for the same
worlds.  Its tables and figure are the report's: ``python -m embedrl.report.transfer
FOLDER`` (``report/transfer.py``).
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from embedrl.config import UserError, integer_option
from embedrl.evolution.rebuild import best_genomes, condition_of, run_embeddings
from embedrl.runs import TRANSFER_COLUMNS, read_transfer_rows, write_rows
from embedrl.sim import Arena
from embedrl.sim.generate import held_out_seeds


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
    rows = read_transfer_rows(path)
    done = {(r["method"], r["arena"]) for r in rows if same_worlds(r, worlds)}
    todo = [j for j in jobs if (j.method, j.arena) not in done]
    arenas = worlds.arenas() if todo else []
    for job in tqdm(todo, desc=f"{worlds.count} held-out worlds", unit="job",
                    disable=not sys.stderr.isatty()):
        rows = [r for r in rows if not ((r["method"], r["arena"]) == (job.method, job.arena)
                                        and same_worlds(r, worlds))]
        rows += evaluate_job(job, worlds, arenas)
        write_rows(path, sorted(rows, key=lambda r: (r["arena"], r["method"], r["worlds_seed"],
                                                     r["run"], r["world"])), TRANSFER_COLUMNS)
    return [path]


def same_worlds(row: dict, worlds: Worlds) -> bool:
    """Whether ``row`` is of one of ``worlds``."""
    return (row["worlds_seed"], row["obstacles"]) == (worlds.seed, worlds.obstacles) \
        and row["world"] < worlds.count


