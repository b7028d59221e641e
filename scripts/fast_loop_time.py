"""The fast loop alone on IBP.72's first generation (one_obstacle, 20 runs), lap skipping on
and off, best of 3: seconds in all and in the step kernel.  Runs on this checkout or an old
one, to compare the two side by side on one machine (alternate them: its speed drifts):

    NUMBA_NUM_THREADS=1 PYTHONPATH=/tmp/base/src python scripts/fast_loop_time.py --old
    NUMBA_NUM_THREADS=1 python scripts/fast_loop_time.py

``--old``: the positional ``evaluate`` of commits before 558ee87's parent e37c4a0."""

import sys
import time

from embedrl.config import compose
from embedrl.embedding.stage import fitted_embedding, physics_of
from embedrl.evolution.evaluate import evaluate
from embedrl.evolution.loop import first_population
from embedrl.policy import IBP
from embedrl.sim import Arena

old = "--old" in sys.argv
cfg = compose(["arena=one_obstacle", "embedding=identity", "sensors=72", "runs=20"])
emb, _ = fitted_embedding(cfg)
policy, arena, physics = IBP(5, emb.dim), Arena.from_config(cfg.arena), physics_of(cfg)
_, flat = first_population(cfg.es, policy.n_params, 0, 20)


def run(genomes, laps, timing):
    if old:
        return evaluate(genomes, arena, 72, emb, policy, physics, engine="fast", laps=laps,
                        timing=timing)
    from embedrl.evolution.engine import Engine
    return evaluate(genomes, arena=arena, sensors=72, embedding=emb, policy=policy,
                    physics=physics, engine=Engine(kind="fast", laps=laps), timing=timing)


for laps in ("skip", "off"):
    run(flat[:1], laps, {})                       # compiled (or loaded) before timing
    best = None
    for _ in range(3):
        timing = {}
        t0 = time.perf_counter()
        ev = run(flat, laps, timing)
        spent = time.perf_counter() - t0
        if best is None or spent < best[0]:
            best = (spent, timing, ev.search)
    spent, timing, search = best
    print(f"laps={laps}: {spent:.2f} s, step kernel {timing['step']:.2f} s, "
          f"{ev.episodes.robot_steps} robot-steps, {search.skipped} skipped")
