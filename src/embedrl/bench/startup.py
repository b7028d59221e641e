"""``python -m embedrl.bench startup [--rounds 5]``: what a small job's process costs, with
its first load of the heavy libraries run under ``embedrl.lazy.collector_paused`` (as every
job runs) and without it (the peer), the two started in turn in each round.

The job is the kill soak's (``tests/test_soak.py``): IBP.3 in one_obstacle, two runs of 12
evaluations, a fresh folder each time, the readings from a cache filled before the first
round, so what is measured is mostly a process's start: its imports, two Hydra composes,
two generations and the pictures.  The peer freezes Python's (nearly empty) heap as its
first act, ``gc.freeze()``, so that ``collector_paused`` finds a process that froze its heap
itself and runs the block as it is: the collector then walks the heap as Python's defaults
say while torch, numba and matplotlib load.  Printed: the CPU seconds (user + system, of the
process and what it waited for) and the wall seconds of each side, median and range.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from embedrl.bench import rounds_from

JOB = ["arena=one_obstacle", "embedding=identity", "sensors=3", "runs=2", "max_evals=12",
       "sim.max_steps=300", "collect.pool=3000", "collect.n_d=300", "es.popsize=6"]
# the job's own command line, with an optional gc.freeze() first: python -m embedrl, as runpy
START = ("import gc, runpy, sys\n{freeze}"
         "sys.argv = ['embedrl', *sys.argv[1:]]\n"
         "runpy.run_module('embedrl', run_name='__main__', alter_sys=True)\n")
SIDES = {"paused (as a job runs)": "", "collector as Python's defaults (peer)": "gc.freeze()\n"}


def one_job(freeze: str, folder: Path, env: dict) -> tuple[float, float]:
    """(CPU seconds, wall seconds) of one job's process, run to its end in ``folder``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", START.format(freeze=freeze), *JOB,
                           f"hydra.run.dir={folder}"], env=env, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode:
        raise RuntimeError(f"the job failed: {done.stderr[-2000:]}")
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), wall


def main(argv=None):
    rounds = rounds_from(argv, prog="python -m embedrl.bench startup", doc=__doc__,
                         default=5, what="processes of each side")
    # lazy: bench.timing loads torch; the processes measured load their own
    from embedrl.bench.timing import table
    with tempfile.TemporaryDirectory(prefix="embedrl-bench-startup-") as work:
        env = {**os.environ, "EMBEDRL_CACHE": str(Path(work) / "cache"),
               "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
        one_job("", Path(work) / "warm", env)        # the readings into the cache
        times: dict[str, list[tuple[float, float]]] = {side: [] for side in SIDES}
        for r in range(rounds):
            for side, freeze in SIDES.items():
                times[side].append(one_job(freeze, Path(work) / f"{r}-{len(freeze)}", env))
            print(f"round {r + 1} of {rounds}", file=sys.stderr)
    rows = []
    for side, pairs in times.items():
        cpu, wall = zip(*pairs, strict=True)
        rows.append({"process": side, "cpu_s": statistics.median(cpu),
                     "cpu_range": f"{min(cpu):.2f} to {max(cpu):.2f}",
                     "wall_s": statistics.median(wall),
                     "wall_range": f"{min(wall):.2f} to {max(wall):.2f}"})
    print(table(rows, ["process", "cpu_s", "cpu_range", "wall_s", "wall_range"]))
    print(f"medians of {rounds} processes each, started in turn; CPU: user + system")
