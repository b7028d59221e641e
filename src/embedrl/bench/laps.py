"""``python -m embedrl.bench laps [FOLDER] [--quick]``: lap skipping's contract, measured.

For each committed job below FOLDER (default ``results/paper``) and each round its fitness
record holds (after 100 and after 250 evaluations), the runs are replayed from
``fitness.npy`` (ask, tell the record: no simulation) and one more generation is asked of
them; the fast loop evaluates it with ``engine.laps=off`` and ``skip`` on the same genomes.
Printed per generation: episodes, time-outs, the share of robot-steps skipped, the episodes
skipped and rewound (their last lap disagreed), how many outcomes (goal, bump, time-out and
the step) moved, how many fitness values moved and by how much at most, and the seconds of
each loop.  What the contract allows (``evolution/numba_backend/laps.py``): no outcome
moves, a skipped episode's fitness within 1e-6, every other episode bit for bit.
``--quick``: two jobs.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf

from embedrl.bench.timing import table
from embedrl.evolution.optimizers import make_optimizer
from embedrl.evolution.rebuild import condition_of

ONE = ["Isomap.72.2", "KernelPCA.24.5", "IBP.6", "IBP.72", "KernelPCA.72.2", "Isomap.12.5",
       "Isomap.6.2", "IBP.24"]
TWO = ["Isomap.72.2", "KernelPCA.24.5", "IBP.6", "IBP.24", "KernelPCA.6.2", "Isomap.24.10",
       "KernelPCA.72.2", "Isomap.12.2", "IBP.72", "Isomap.6.2"]
ROUNDS = (100, 250)


def next_generation(folder: Path, generations: int):
    """(condition, genomes [runs * popsize, n]): the job's runs replayed through its first
    ``generations`` recorded generations, and the genomes they ask next."""
    condition = condition_of(folder)
    record = np.load(folder / "fitness.npy")[:generations]
    cfg = condition.config
    optimizer = make_optimizer(OmegaConf.create(cfg["es"]))
    strategies = optimizer.start(condition.policy.n_params, int(cfg["seed"]), record.shape[1])
    for fitness in record:
        strategies = optimizer.tell(strategies, optimizer.ask(strategies), fitness)
    genomes = optimizer.ask(strategies)
    return condition, torch.as_tensor(genomes.reshape(-1, genomes.shape[-1]),
                                      dtype=torch.float32)


def measure(folder: Path, generations: int) -> dict:
    condition, flat = next_generation(folder, generations)
    t0 = time.perf_counter()
    off = condition.evaluate(flat, engine=condition.engine.replace(laps="off"))
    t_off = time.perf_counter() - t0
    t0 = time.perf_counter()
    skip = condition.evaluate(flat, engine=condition.engine.replace(laps="skip"))
    t_skip = time.perf_counter() - t0
    a, b = off.episodes, skip.episodes
    same = (a.steps == b.steps) & (a.reached == b.reached) & (a.bumped == b.bumped)
    moved = (a.reward.double() - b.reward.double()).abs().numpy()
    touched = np.zeros(moved.shape[0], bool)
    touched[list(skip.search.touched)] = True
    timeouts = (a.steps == condition.physics.max_steps) & ~a.reached & ~a.bumped
    return {"arena": folder.parts[-3], "method": folder.parts[-2],
            "generation": generations + 1, "episodes": int(a.steps.numel()),
            "time-outs": int(timeouts.sum()),
            "skipped": f"{skip.search.skipped / a.robot_steps:.0%}",
            "episodes skipped": skip.search.skipped_episodes, "rewound": skip.search.rewound,
            "outcomes moved": int((~same).sum()), "fitness moved": int((moved > 0).sum()),
            "largest move": float(moved.max()),
            "untouched moved": int((moved[~touched] > 0).sum()),
            "off s": t_off, "skip s": t_skip, "_robot_steps": int(a.robot_steps),
            "_skipped": skip.search.skipped}


def jobs(root: Path, quick: bool) -> list[tuple[Path, int]]:
    """(job folder, generations to replay) for each job and round the record holds."""
    picked = [("one_obstacle", "Isomap.72.2"), ("two_obstacles", "KernelPCA.24.5")] if quick \
        else [("one_obstacle", m) for m in ONE] + [("two_obstacles", m) for m in TWO]
    out = []
    for arena, method in picked:
        folder = root / arena / method / "seed0"
        if not (folder / "fitness.npy").is_file():
            continue
        gens, _, popsize = np.load(folder / "fitness.npy", mmap_mode="r").shape
        for evaluations in ROUNDS[:1] if quick else ROUNDS:
            g = math.ceil(evaluations / popsize)
            if g <= gens:
                out.append((folder, g))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m embedrl.bench laps", description=__doc__)
    ap.add_argument("folder", nargs="?", default="results/paper", type=Path)
    ap.add_argument("--quick", action="store_true", help="two jobs, after 100 evaluations")
    args = ap.parse_args(argv)
    todo = jobs(args.folder, args.quick)
    if not todo:
        raise SystemExit(f"error: no job of the grid with a fitness record under {args.folder}")
    rows = []
    for folder, g in todo:
        rows.append(measure(folder, g))
        r = rows[-1]
        print(f"  {r['arena']} {r['method']} generation {r['generation']}: "
              f"{r['outcomes moved']} outcomes moved, {r['skipped']} skipped", flush=True)
    steps = sum(r["_robot_steps"] for r in rows)
    total = {"arena": "all", "method": f"{len(rows)} generations",
             "episodes": sum(r["episodes"] for r in rows),
             "time-outs": sum(r["time-outs"] for r in rows),
             "skipped": f"{sum(r['_skipped'] for r in rows) / steps:.0%}",
             **{k: sum(r[k] for r in rows) for k in ("episodes skipped", "rewound",
                                                     "outcomes moved", "fitness moved",
                                                     "untouched moved", "off s", "skip s")},
             "largest move": max(r["largest move"] for r in rows)}
    cols = [c for c in rows[0] if not c.startswith("_")]
    print(f"lap skipping against the loop that senses every step, on late generations of "
          f"{args.folder} (fast loop, torch threads {torch.get_num_threads()})")
    print(table(rows + [total], cols))


if __name__ == "__main__":
    main()
