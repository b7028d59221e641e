"""``python -m embedrl.bench compose [--rounds 20]``: what a Hydra compose costs with each
config file read once a process (``embedrl.hydra_files``, as every embedrl process composes)
and with Hydra reading and parsing every file at every compose (the peer,
``hydra_files.read_each_time``), the two in turn in each round, in this process.

The configs are a job of the kill soak (``tests/test_soak.py``), a Kernel PCA run under
PGPE with sonar faults, and one of the paper's grid with its hydra node: each round composes
each of them once on each side.  Printed: the CPU milliseconds a compose, median and range,
and the peer's median over this side's.
"""

from __future__ import annotations

import statistics
import time

import embedrl.hydra_files as hydra_files
from embedrl.bench import rounds_from
from embedrl.config import compose

CONFIGS = [
    ["arena=one_obstacle", "embedding=identity", "sensors=3", "runs=2", "max_evals=60",
     "sim.max_steps=300", "collect.pool=3000", "collect.n_d=300", "es.popsize=6"],
    ["embedding=kpca", "sensors=24", "dim=5", "es=pgpe", "faults=noise"],
    ["+experiment=paper", "embedding=isomap", "sensors=12", "dim=10"],
]
SIDES = ("each file read once (as embedrl composes)", "every file read each time (peer)")


def compose_ms(configs: list[list[str]]) -> float:
    """CPU milliseconds of one compose, averaged over ``configs`` (each composed once)."""
    t0 = time.process_time()
    for overrides in configs:
        compose(overrides, keep_hydra=True)
    return (time.process_time() - t0) / len(configs) * 1000


def main(argv=None):
    rounds = rounds_from(argv, prog="python -m embedrl.bench compose", doc=__doc__,
                         default=20, what="composes of each config and side")
    # lazy: bench.timing loads torch, which a compose does not need
    from embedrl.bench.timing import table
    hydra_files.install()
    compose_ms(CONFIGS)                      # Hydra's imports and plugins, the files kept
    times: dict[str, list[float]] = {side: [] for side in SIDES}
    for _ in range(rounds):
        times[SIDES[0]].append(compose_ms(CONFIGS))
        with hydra_files.read_each_time():
            times[SIDES[1]].append(compose_ms(CONFIGS))
    rows = [{"compose": side, "cpu_ms": statistics.median(ms),
             "cpu_range": f"{min(ms):.0f} to {max(ms):.0f}"} for side, ms in times.items()]
    print(table(rows, ["compose", "cpu_ms", "cpu_range"]))
    ratio = rows[1]["cpu_ms"] / rows[0]["cpu_ms"]
    print(f"medians of {rounds} rounds of {len(CONFIGS)} configs, in turn; the peer takes "
          f"{ratio:.2f}x the CPU")
