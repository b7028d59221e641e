"""``python -m embedrl.bench evolve``: the fast loop against the reference loop, on the same
genomes in the same run.

For each condition (runs = 20 in lockstep, one simulator batch a generation, the first
generations from CMA-ES's start) both loops evaluate every generation's genomes; the table
gives seconds per generation, robot-steps per second, the speed-up, the incremental
neighbour search's hit rate, and how many episodes ended differently.  The second table
is the cost of a step with few robots (one genome's five examinations): the fixed cost per
step that dominates a generation's long tail.

``--after N`` times instead one generation after N evaluations, continuing the fast loop's
own runs (evolved once into ``$EMBEDRL_CACHE/bench/``), on the reference loop and on the
fast loop with lap skipping off and on (``engine.laps``: the robot-steps simulated and
skipped, the time of each, the episodes whose outcome moved and the largest change of a
fitness), and splits the fast loop's time: robot-steps in episodes that run to the
time-out against the others; the step kernel (and, of it, the sonar alone, replayed over
the generation's recorded poses), the scans' GEMM and kernel, and the Python loop around
them."""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np
import torch

from embedrl.bench.timing import table
from embedrl.config import compose
from embedrl.evolution import evolve
from embedrl.evolution.checkpoint import RunFolder
from embedrl.evolution.condition import Condition
from embedrl.evolution.engine import Engine
from embedrl.evolution.loop import ask_genomes
from embedrl.evolution.numba_backend import kernels
from embedrl.evolution.numba_backend.episodes import no_faults, world_of
from embedrl.evolution.optimizers import make_optimizer
from embedrl.paths import cache_dir
from embedrl.sim.sonar import sensor_offsets

# a late generation's two conditions (the grid's slowest kinds of tail)
LATE = [
    ["arena=one_obstacle", "embedding=isomap", "sensors=72", "dim=2"],
    ["arena=two_obstacles", "embedding=kpca", "sensors=24", "dim=5"],
]
CONDITIONS = [
    ["arena=one_obstacle", "embedding=identity", "sensors=72"],
    ["arena=one_obstacle", "embedding=isomap", "sensors=72", "dim=2"],
    ["arena=two_obstacles", "embedding=kpca", "sensors=24", "dim=5"],
]


def bench_condition(overrides: list[str], generations: int) -> tuple[dict, dict]:
    cfg = compose(overrides)
    device = torch.device(cfg.device)
    condition = Condition.from_config(cfg)
    policy = condition.policy
    optimizer = make_optimizer(cfg.es)
    strategies = optimizer.start(policy.n_params, cfg.seed, cfg.runs)
    # compile (or load the compiled kernels) before timing, on a genome CMA-ES did not ask
    warm = torch.full((1, policy.n_params), float(cfg.es.x0), device=device)
    condition.evaluate(warm, engine=Engine(kind="fast"))
    t = {"reference": 0.0, "fast": 0.0}
    steps, differ, episodes, hits, queries, first = 0, 0, 0, 0, 0, None
    for _ in range(generations):
        genomes, flat = ask_genomes(optimizer, strategies, device)
        first = flat if first is None else first
        results = {}
        for engine in ("reference", "fast"):
            t0 = time.perf_counter()
            results[engine] = condition.evaluate(flat, engine=Engine(kind=engine))
            t[engine] += time.perf_counter() - t0
        ref, fast = results["reference"].episodes, results["fast"].episodes
        steps += ref.robot_steps
        differ += int(((ref.steps != fast.steps) | (ref.reached != fast.reached)).sum())
        episodes += ref.steps.numel()
        search = results["fast"].search
        if search is not None and search.queries:
            hits, queries = hits + search.hits, queries + search.queries
        fitness = results["fast"].fitness.numpy().reshape(cfg.runs, -1)
        strategies = optimizer.tell(strategies, genomes, fitness)
    row = {"condition": cfg.method,
           "runs x popsize": f"{cfg.runs} x {optimizer.popsize(policy.n_params)}",
           "reference s / gen": t["reference"] / generations,
           "fast s / gen": t["fast"] / generations,
           "reference robot-steps/s": steps / t["reference"],
           "fast robot-steps/s": steps / t["fast"],
           "fast / reference": t["reference"] / t["fast"],
           "neighbour hit rate": f"{hits / queries:.3f}" if queries else "-",
           "episodes differing": f"{differ} of {episodes}"}
    return row, per_step_cost(cfg.method, first, condition)


def per_step_cost(method, genomes, condition) -> dict:
    """Seconds per step with 5 robots: the first genome whose episodes run longest."""
    longest = max(range(min(12, genomes.shape[0])), key=lambda g: int(
        condition.evaluate(genomes[g:g + 1], engine=Engine(kind="fast")).episodes.steps.max()))
    one = genomes[longest:longest + 1]
    out = {"condition": method}
    for engine in ("reference", "fast"):
        t0 = time.perf_counter()
        ev = condition.evaluate(one, engine=Engine(kind=engine))
        dt = time.perf_counter() - t0
        out[f"{engine} us / step"] = 1e6 * dt / int(ev.episodes.steps.max())
    out["steps"] = int(ev.episodes.steps.max())
    return out


def late_generation(overrides: list[str], after: int) -> dict:
    """One generation after ``after`` evaluations: the reference loop, the fast loop with
    lap skipping off (taken apart) and on, all on the same genomes."""
    cfg = compose(overrides + [f"max_evals={after}"])
    folder = cache_dir() / "bench" / f"{cfg.arena.name}_{cfg.method}_runs{cfg.runs}_{after}"
    result = evolve(cfg, folder, show_progress=False)      # resumes: cheap the second time
    state = RunFolder(folder).load()
    genomes, flat = ask_genomes(make_optimizer(cfg.es), state.strategies,
                                torch.device(cfg.device))
    condition = result.condition
    fast = condition.engine.replace(kind="fast")
    timing: dict = {}
    t0 = time.perf_counter()
    off = condition.evaluate(flat, engine=fast.replace(laps="off"), record=True, timing=timing)
    t_off = time.perf_counter() - t0
    t0 = time.perf_counter()
    skip = condition.evaluate(flat, engine=fast.replace(laps="skip"))
    t_skip = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = condition.evaluate(flat, engine=fast.replace(kind="reference"))
    t_ref = time.perf_counter() - t0
    e = off.episodes
    steps = int(e.robot_steps)
    timeout = (e.steps == condition.physics.max_steps) & ~e.reached & ~e.bumped
    sonar = sonar_alone(e, condition.arena, int(cfg.sensors), condition.physics)
    per = 1e6 / steps
    differ = int(((ref.episodes.steps != e.steps) | (ref.episodes.reached != e.reached)).sum())
    skipped = skip.search.skipped
    same = (skip.episodes.steps == e.steps) & (skip.episodes.reached == e.reached)
    return {"condition": f"{cfg.method} {cfg.arena.name}",
            "generation": state.generation + 1, "episodes": e.steps.numel(),
            "robot-steps": steps,
            "in time-outs": f"{float(e.steps[timeout].sum()) / steps:.0%}",
            "simulated": steps - skipped, "skipped": f"{skipped / steps:.0%}",
            "reference s": t_ref, "fast s (laps off)": t_off, "fast s (laps skip)": t_skip,
            "skip speed-up": t_off / t_skip, "skip / reference": t_ref / t_skip,
            "skipped episodes": skip.search.skipped_episodes,
            "outcomes unlike off": int((~same).sum()),
            "largest fitness change": float((skip.fitness - off.fitness).abs().max()),
            "fast us / robot-step": t_off * per,
            "step kernel us": timing["step"] * per, "of it sonar us": sonar * per,
            "scans": int(timing["scans"]), "scan GEMM us": timing["gemm"] * per,
            "scan kernel us": timing["scan"] * per,
            "Python us": (t_off - timing["step"] - timing["gemm"] - timing["scan"]) * per,
            "hit rate": f"{off.search.hit_rate:.3f}" if off.search and off.search.queries
            else "-",
            "episodes differing (ref)": f"{differ} of {e.steps.numel()}"}


def sonar_alone(episodes, arena, n_sensors, physics) -> float:
    """Seconds the fast loop's sonar kernel takes over a generation's recorded poses (every
    robot at every step it ran), one thread, as in the step kernel."""
    traj = np.ascontiguousarray(episodes.trajectory.numpy())
    offsets = sensor_offsets(n_sensors, dtype=torch.float32).double().numpy()[None, :]
    world = world_of(arena, physics, offsets)
    B = traj.shape[1]
    buffers = (np.empty((B, world.rects.shape[0]), np.float32),
               np.empty((B, 3, n_sensors), np.float32), np.empty((B, n_sensors), np.float32))
    faults = no_faults(B, n_sensors)
    steps = episodes.steps.numpy()
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        kernels.sonar_pass(traj, steps, 0, world, *buffers, faults)           # compile
        t0 = time.perf_counter()
        for t in range(int(steps.max())):
            kernels.sonar_pass(traj, steps, t, world, *buffers, faults)
        return time.perf_counter() - t0
    finally:
        numba.set_num_threads(threads)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m embedrl.bench evolve", description=__doc__)
    ap.add_argument("--generations", type=int, default=2)
    ap.add_argument("--after", type=int, default=0,
                    help="time one generation after this many evaluations (0: from the start)")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("overrides", nargs="*", help="config overrides for every condition "
                    "(sim.max_steps=200 collect.n_d=400 for a smoke run)")
    args = ap.parse_args(argv)
    extra = [f"runs={args.runs}", f"device={args.device}", *args.overrides]
    if args.after:
        late = [LATE[0] + extra, LATE[1] + extra]
        rows = []
        for overrides in late:
            rows.append(late_generation(overrides, args.after))
            print(f"  {rows[-1]['condition']}: {rows[-1]['fast s (laps skip)']:.1f} s", flush=True)
        print(f"evolution bench: one generation after {args.after} evaluations, continuing the "
              f"fast loop's runs; every loop on its genomes, device {args.device}, numba "
              f"threads {_numba_threads()}; us are per robot-step of the fast loop, laps off")
        cols = list(rows[0])
        print(table(rows, cols[:6]))
        print()
        print(table(rows, [cols[0]] + cols[6:15]))
        print()
        print(table(rows, [cols[0]] + cols[15:]))
        return
    rows, steps = [], []
    for overrides in CONDITIONS:
        row, step = bench_condition(overrides + extra, args.generations)
        rows.append(row)
        steps.append(step)
        print(f"  {row['condition']}: {row['fast / reference']:.1f}x", flush=True)
    print(f"evolution bench: {args.generations} generations from the start, both loops on the "
          f"same genomes, device {args.device}, torch threads {torch.get_num_threads()}")
    print(table(rows, list(rows[0])))
    print()
    print("one genome (5 robots), its longest episode: the cost of a step with few robots")
    print(table(steps, list(steps[0])))
    total_ref = sum(r["reference s / gen"] for r in rows)
    total_fast = sum(r["fast s / gen"] for r in rows)
    mean = np.mean([r["fast / reference"] for r in rows])
    print(f"\nthe three conditions together: reference {total_ref:.3g} s, fast "
          f"{total_fast:.3g} s a generation: {total_ref / total_fast:.1f}x (mean {mean:.1f}x)")


def _numba_threads() -> int:
    return numba.get_num_threads()


if __name__ == "__main__":
    main()
