"""What training on a distribution of worlds costs (``arena.per_generation``): the first
generation of 20 runs (CMA-ES's start) evaluated in one generated world and in the 4 worlds
drawn for it, on the fast loop, best of 2, for IBP.72, Isomap.72.2 and KernelPCA.24.5.
Writes docs/generalization/worlds_cost.csv:

    NUMBA_NUM_THREADS=1 python scripts/worlds_cost.py"""

import time
from pathlib import Path

from embedrl.config import compose
from embedrl.evolution.condition import Condition
from embedrl.evolution.loop import first_population

CONDITIONS = [["embedding=identity", "sensors=72"],
              ["embedding=isomap", "sensors=72", "dim=2"],
              ["embedding=kpca", "sensors=24", "dim=5"]]
rows = ["method,worlds,seconds,robot_steps,seconds_per_world"]
for overrides in CONDITIONS:
    for arena in ("generated", "generated_k4"):
        cfg = compose([f"arena={arena}", "runs=20", *overrides])
        condition = Condition.from_config(cfg)
        _, flat = first_population(cfg.es, condition.policy.n_params, 0, 20)
        worlds = condition.arenas(1)
        best, steps = None, 0
        for _ in range(2):
            t0 = time.perf_counter()
            steps = sum(condition.with_arena(w).evaluate(flat).episodes.robot_steps
                        for w in worlds)
            spent = time.perf_counter() - t0
            best = spent if best is None else min(best, spent)
        rows.append(f"{cfg.method},{len(worlds)},{best:.2f},{steps},{best / len(worlds):.2f}")
        print(rows[-1], flush=True)
out = Path(__file__).resolve().parents[1] / "docs" / "generalization" / "worlds_cost.csv"
out.write_text("\n".join(rows) + "\n")
