"""``python -m embedrl.bench evolve``: seconds per generation and robot-steps per second of
the evolution loop (runs = 20 in lockstep, one simulator batch a generation), for identity
with 72 sensors and for Isomap 72 to 2 in the one-obstacle arena.

Peer, in the same run: the same genomes evaluated one individual at a time (a batch of
its 5 examinations), as a simulator that steps one robot team at a time would."""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from embedrl.bench.timing import table
from embedrl.config import compose
from embedrl.embedding.stage import fitted_embedding, physics_of
from embedrl.evolution.evaluate import evaluate
from embedrl.evolution.loop import ask_genomes, new_strategy
from embedrl.policy import IBP
from embedrl.sim import Arena


def bench_condition(overrides: list[str], generations: int, peer_genomes: int) -> dict:
    cfg = compose(overrides)
    device = torch.device(cfg.device)
    embedding, _ = fitted_embedding(cfg)
    policy = IBP(int(cfg.policy.n_instances), embedding.dim)
    arena = Arena.from_config(cfg.arena, device)
    physics = physics_of(cfg)
    strategies = [new_strategy(policy.n_params, cfg.es, cfg.seed, r) for r in range(cfg.runs)]
    times, steps, first = [], [], None
    for _ in range(generations):
        genomes, flat = ask_genomes(strategies, device)
        first = flat if first is None else first
        t0 = time.perf_counter()
        result = evaluate(flat, arena, int(cfg.sensors), embedding, policy, physics)
        times.append(time.perf_counter() - t0)
        steps.append(result.episodes.robot_steps)
        fitness = result.fitness.numpy().reshape(cfg.runs, -1)
        for r, es in enumerate(strategies):
            es.tell(list(genomes[r]), list(-fitness[r]))
    t_peer, s_peer = 0.0, 0
    for g in range(min(peer_genomes, first.shape[0])):
        t0 = time.perf_counter()
        ev = evaluate(first[g:g + 1], arena, int(cfg.sensors), embedding, policy, physics)
        t_peer += time.perf_counter() - t0
        s_peer += ev.episodes.robot_steps
    return {"condition": cfg.method, "runs x popsize": f"{cfg.runs} x {strategies[0].popsize}",
            "s / generation": float(np.mean(times)), "robot-steps/s": sum(steps) / sum(times),
            "peer: one individual at a time, robot-steps/s": s_peer / t_peer,
            "batched / peer": (sum(steps) / sum(times)) / (s_peer / t_peer)}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m embedrl.bench evolve", description=__doc__)
    ap.add_argument("--generations", type=int, default=2)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--peer-genomes", type=int, default=6)
    ap.add_argument("--device", default="cpu")
    args = ap.parse_args(argv)
    common = ["arena=one_obstacle", f"runs={args.runs}", f"device={args.device}"]
    rows = [bench_condition(common + ["embedding=identity", "sensors=72"], args.generations,
                            args.peer_genomes),
            bench_condition(common + ["embedding=isomap", "sensors=72", "dim=2"],
                            args.generations, args.peer_genomes)]
    print(f"evolution bench: one_obstacle, {args.generations} generations from the start, "
          f"device {args.device}, torch threads {torch.get_num_threads()}")
    print(table(rows, list(rows[0])))


if __name__ == "__main__":
    main()
