"""The fast loop alone, best of 3 (of 5 with ``--one``), to compare two checkouts side by side
on one machine (alternate them: its speed drifts):

    NUMBA_NUM_THREADS=1 PYTHONPATH=/tmp/base/src python scripts/fast_loop_time.py --old
    NUMBA_NUM_THREADS=1 python scripts/fast_loop_time.py [--condition kpca:24:5] [--one]

Default: IBP.72's first generation (one_obstacle, 20 runs), lap skipping on and off:
seconds in all and in the step kernel.  ``--condition EMBEDDING:SENSORS:DIM`` another
condition; ``--one`` the cost of a step with few robots instead: the genome of the first 12
whose episodes run longest, alone (5 robots), in us a step.  ``--old``: the positional
``evaluate`` of commits before 558ee87's parent e37c4a0."""

import sys
import time

from embedrl.config import compose
from embedrl.evolution.evaluate import evaluate
from embedrl.evolution.loop import first_population
from embedrl.policy import IBP
from embedrl.sim import Arena

old, one = "--old" in sys.argv, "--one" in sys.argv
name, sensors, dim = "identity", 72, 2
if "--condition" in sys.argv:
    name, sensors, dim = sys.argv[sys.argv.index("--condition") + 1].split(":")
    sensors, dim = int(sensors), int(dim)
cfg = compose(["arena=one_obstacle", f"embedding={name}", f"sensors={sensors}", f"dim={dim}",
               "runs=20"])
try:                                        # this checkout: the run spec
    from embedrl.evolution.spec import RunSpec
    spec = RunSpec.from_config(cfg)
    (emb, _), physics = spec.fitted_embedding(), spec.sim
except ImportError:                         # an older one (--old): stage took the config
    from embedrl.embedding.stage import fitted_embedding, physics_of
    emb, physics = fitted_embedding(cfg)[0], physics_of(cfg)
policy, arena = IBP(5, emb.dim), Arena.from_config(cfg.arena)
_, flat = first_population(cfg.es, policy.n_params, 0, 20)


def run(genomes, laps, timing):
    if old:
        return evaluate(genomes, arena, sensors, emb, policy, physics, engine="fast",
                        laps=laps, timing=timing)
    from embedrl.evolution.engine import Engine
    return evaluate(genomes, arena=arena, sensors=sensors, embedding=emb, policy=policy,
                    physics=physics, engine=Engine(kind="fast", laps=laps), timing=timing)


if one:
    longest = max(range(12), key=lambda g: int(
        run(flat[g:g + 1], "skip", {}).episodes.steps.max()))
    best = None
    for _ in range(5):
        t0 = time.perf_counter()
        ev = run(flat[longest:longest + 1], "skip", {})
        best = min(best or 1e9, time.perf_counter() - t0)
    steps = int(ev.episodes.steps.max())
    print(f"{cfg.method}, one genome: {1e6 * best / steps:.1f} us a step over {steps} steps")
    sys.exit()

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
    print(f"{cfg.method} laps={laps}: {spent:.2f} s, step kernel {timing['step']:.2f} s, "
          f"{ev.episodes.robot_steps} robot-steps, {search.skipped} skipped")
