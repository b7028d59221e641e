"""``python -m embedrl.evaluate.steps FOLDER [runs=5] [max_evals=100]``: the robot-steps an
evolution run spent, counted by running its generations again.

An evolution run's ``metrics.csv`` counts fitness evaluations (five episodes each) but not
their length, and an episode lasts from a few hundred steps (a bump, a goal) to the 10,000-step
time-out (a robot circling).  To put CMA-ES beside PPO at equal robot-steps, each job below
FOLDER that keeps ``fitness.npy`` is run again: every generation's genomes are asked of the
run's own CMA-ES (seeded as the run was), simulated on the job's engine, checked against the
recorded fitness **bit for bit** (a replay that differs is an error, not a number), and told
the recorded fitness.  The first ``runs`` runs (their episodes do not depend on the others in
the batch) up to ``max_evals`` evaluations; it costs what the simulation of those
generations cost.

Writes ``robot_steps.csv`` into each job folder: ``run, generation, evaluations,
robot_steps`` (robot-steps so far, over the run's whole population and its five starts).
A job whose file already covers the request is skipped, so a stopped call loses at most the
job it was in.  Options: ``runs``, ``max_evals``, ``methods=IBP.6,Isomap.72.2``,
``arenas=one_obstacle``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from embedrl.cache import atomic_write_bytes, csv_text
from embedrl.config import UserError, run_cli
from embedrl.evaluate import parse_folder_options
from embedrl.evolution.optimizers import make_optimizer
from embedrl.evolution.rebuild import condition_of
from embedrl.runs import read_steps

COLUMNS = ["run", "generation", "evaluations", "robot_steps"]
_KEYS = {"runs", "max_evals", "methods", "arenas"}


def count_job(folder: Path, runs: int, max_evals: int, show: bool | None = None
              ) -> list[dict]:
    """Rows of ``robot_steps.csv`` for the job in ``folder``: its first ``runs`` runs, the
    generations up to ``max_evals`` evaluations (or as many as ``fitness.npy`` records)."""

    # lazy: evolution.evaluate loads numba, scipy; this module does not
    from embedrl.evolution.evaluate import fault_keys
    condition = condition_of(folder)
    spec = condition.spec
    if not (folder / "fitness.npy").is_file():
        raise UserError(f"{folder} has no fitness.npy: only a run that records its fitness "
                        "can be run again")
    record = np.load(folder / "fitness.npy")                 # [generations, runs, popsize]
    runs = min(runs, record.shape[1])
    optimizer = make_optimizer(spec.es)
    strategies = optimizer.start(condition.policy.n_params, spec.seed, runs)
    popsize, S = optimizer.popsize(condition.policy.n_params), condition.arena.starts.shape[0]
    if record.shape[2] != popsize:
        raise UserError(f"{folder}/fitness.npy has populations of {record.shape[2]}, its "
                        f"config.yaml gives {popsize}")
    generations = min(len(record), math.ceil(max_evals / popsize))
    faults = spec.faults if "faults" in spec.config else None
    totals = np.zeros(runs, dtype=np.int64)
    rows = []
    bar = tqdm(range(generations), desc=f"{condition.arena.name} {spec.method}", leave=False,
               disable=not sys.stderr.isatty() if show is None else not show)
    for g in bar:
        genomes = optimizer.ask(strategies)                             # [runs, popsize, n]
        flat = torch.as_tensor(genomes.reshape(runs * popsize, -1), dtype=torch.float32)
        kw = {}
        if faults is not None and faults.active:
            kw = {"faults": faults, "fault_keys": fault_keys(spec.seed, g + 1, runs,
                                                             popsize, S)}
        ev = condition.evaluate(flat, **kw)
        fitness = ev.fitness.numpy().reshape(runs, popsize)
        if not np.array_equal(fitness, record[g, :runs]):
            worst = float(np.abs(fitness - record[g, :runs]).max())
            raise UserError(f"{folder}: generation {g + 1} run again differs from fitness.npy "
                            f"(by up to {worst:.3g}); its episodes are not the recorded ones")
        totals += ev.episodes.steps.view(runs, popsize * S).sum(dim=1).numpy()
        strategies = optimizer.tell(strategies, genomes, record[g, :runs])
        for r in range(runs):
            rows.append({"run": r, "generation": g + 1, "evaluations": (g + 1) * popsize,
                         "robot_steps": int(totals[r])})
    bar.close()
    return rows


def covers(path: Path, runs: int, generations: int) -> bool:
    if not path.is_file():
        return False
    steps = read_steps(path)
    return all(r in steps and len(steps[r]["evaluations"]) >= generations for r in range(runs))


def parse(argv: list[str]) -> tuple[Path, dict[str, str]]:
    folder, options = parse_folder_options(argv, _KEYS, "python -m embedrl.evaluate.steps "
                                           "FOLDER [runs=5] [max_evals=100] [methods=...] "
                                           "[arenas=...]")
    for key in ("runs", "max_evals"):
        if key in options and not (options[key].isdigit() and int(options[key]) >= 1):
            raise UserError(f"{key} = {options[key]!r}: expected an integer >= 1")
    return folder, options


def main(argv: list[str]) -> None:
    # lazy: evaluate.robustness loads numba, scipy; this module does not
    from embedrl.evaluate.robustness import finished_jobs
    folder, options = parse(argv)
    if not folder.is_dir():
        raise UserError(f"{folder} is not a folder: give a run folder or a committed round "
                        "(results/paper)")
    runs, max_evals = int(options.get("runs", 5)), int(options.get("max_evals", 100))
    jobs = [j for j in finished_jobs(folder, options) if (j.path / "fitness.npy").is_file()]
    if not jobs:
        raise UserError(f"no job under {folder} keeps fitness.npy")
    for job in jobs:
        path = job.path / "robot_steps.csv"
        shape = np.load(job.path / "fitness.npy", mmap_mode="r").shape  # [gens, runs, pop]
        generations = min(shape[0], math.ceil(max_evals / shape[2]))
        if covers(path, min(runs, shape[1]), generations):
            print(f"{path}: already counted")
            continue
        rows = count_job(job.path, runs, max_evals)
        atomic_write_bytes(path, csv_text(rows, COLUMNS).encode())
        last = [r["robot_steps"] for r in rows if r["generation"] == generations]
        print(f"{path}: {len(last)} runs x {generations} generations, "
              f"{np.mean(last):,.0f} robot-steps a run")


if __name__ == "__main__":
    sys.exit(run_cli(main))
