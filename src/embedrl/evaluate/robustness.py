"""Best genomes under sonar faults: the rows of ``robustness.csv`` (its tables and figure
are the report's: ``python -m embedrl.report.robustness FOLDER/robustness.csv``)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from embedrl.config import UserError
from embedrl.evolution.rebuild import best_genomes, condition_of
from embedrl.runs import ROBUSTNESS_COLUMNS, find_jobs, read_robustness_rows, write_rows
from embedrl.sim.fault_draws import episode_key
from embedrl.sim.faults import KINDS, Faults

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
    rows = []
    for job in tqdm(jobs, desc=f"faults={kind}", unit="job", disable=not sys.stderr.isatty()):
        rows += evaluate_job(job, levels, draws)
    path = folder / "robustness.csv"
    write_rows(path, _merge(read_robustness_rows(path), rows), ROBUSTNESS_COLUMNS)
    return [path]


def _merge(old: list[dict], new: list[dict]) -> list[dict]:
    key = lambda r: (r["method"], r["arena"], r["run"], r["kind"], r["level"])  # noqa: E731
    fresh = {key(r) for r in new}
    return sorted([r for r in old if key(r) not in fresh] + new,
                  key=lambda r: (r["arena"], r["method"], r["kind"], r["level"], r["run"]))
