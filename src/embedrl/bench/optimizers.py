"""``python -m embedrl.bench optimizers``: each optimizer's own cost per generation (ask and
tell for 20 runs, no simulation) at the genome sizes of the optimizers experiment: IBP.72's
365 numbers, IBP.24's 125, IBP.6's 35 and Isomap.72.2's 15, next to the simulation of one
such generation (``--sim``: a late two_obstacles generation is about 2 s an evaluation of
20 runs, ``docs/performance.md``).  The fitness told is a fixed random draw: the cost of
CMA-ES's covariance update does not depend on it.  ``--out FILE`` writes the table as a
CSV with the commit that measured it (``docs/optimizers/bench.csv``, which the page's table
is rendered from)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from embedrl.bench.timing import table
from embedrl.cache import csv_text
from embedrl.config import compose
from embedrl.evolution.optimizers import KINDS, make_optimizer
from embedrl.paths import code_version

SIZES = {"IBP.72": 365, "IBP.24": 125, "IBP.6": 35, "Isomap.72.2": 15}
# the table's columns and their names in the CSV, names a template can read
CSV_NAMES = {"es": "es", "condition": "condition", "genome": "genome", "popsize": "popsize",
             "ask ms / gen": "ask_ms", "tell ms / gen": "tell_ms",
             "ask + tell ms / gen": "ask_tell_ms"}


def bench_optimizer(kind: str, n: int, runs: int, generations: int) -> dict:
    opt = make_optimizer(compose([f"es={kind}"]).es)
    state = opt.start(n, 0, runs)
    fitness_rng = np.random.default_rng(0)
    ask = tell = 0.0
    for _ in range(generations):
        t0 = time.perf_counter()
        genomes = opt.ask(state)
        t1 = time.perf_counter()
        state = opt.tell(state, genomes, fitness_rng.random(genomes.shape[:2]))
        ask, tell = ask + t1 - t0, tell + time.perf_counter() - t1
    return {"ask ms / gen": 1e3 * ask / generations, "tell ms / gen": 1e3 * tell / generations,
            "popsize": opt.popsize(n)}


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(prog="python -m embedrl.bench optimizers")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--generations", type=int, default=12,
                    help="generations timed (250 evaluations are 12 to 23 of them)")
    ap.add_argument("--optimizers", default=",".join(KINDS))
    ap.add_argument("--out", type=Path, default=None,
                    help="a CSV file for the table (docs/optimizers/bench.csv is the committed)")
    args = ap.parse_args(argv)
    commit, rows = code_version(), []
    for kind in args.optimizers.split(","):
        for method, n in SIZES.items():
            row = bench_optimizer(kind, n, args.runs, args.generations)
            rows.append({"es": kind, "condition": method, "genome": n, **row,
                         "ask + tell ms / gen": row["ask ms / gen"] + row["tell ms / gen"]})
            print(f"{kind} {method}: {rows[-1]['ask + tell ms / gen']:.1f} ms / generation",
                  flush=True)
    print(table(rows, list(CSV_NAMES)))
    if args.out is not None:
        written = [{**{name: f"{r[c]:.4g}" if isinstance(r[c], float) else r[c]
                       for c, name in CSV_NAMES.items()},
                    "runs": args.runs, "generations": args.generations, "commit": commit}
                   for r in rows]
        args.out.write_text(csv_text(written, [*CSV_NAMES.values(), "runs", "generations",
                                               "commit"]))
        print(f"wrote {args.out}")
