"""The evolution loop (SPEC step 5), top to bottom.

``runs`` independent runs of the optimizer ``es`` (CMA-ES by default; ``optimizers``: one
start/ask/tell for all of them; run r of ``seed`` draws from a stream of its own,
``SeedSequence(seed).spawn(runs)[r]``) advance in lockstep.  Each
generation every run's whole population, times the five start poses, is evaluated in one
simulator batch (``evaluate``: the fast loop where it applies).  After every generation the rows of
``metrics.csv`` are appended and a checkpoint is written, so a run that is killed resumes
where it stopped and ends with the same bytes as one never interrupted.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from embedrl.config import UserError
from embedrl.evolution.checkpoint import RunFolder, fmt
from embedrl.evolution.condition import Condition
from embedrl.evolution.evaluate import fault_keys
from embedrl.evolution.loggers import close_logger, log_generation, make_logger
from embedrl.evolution.online import refit, refit_stream, sample_readings
from embedrl.evolution.optimizers import Optimizer, make_optimizer
from embedrl.evolution.spec import RunSpec
from embedrl.evolution.state import RunState
from embedrl.paths import code_version

log = logging.getLogger("embedrl")


def ask_genomes(optimizer: Optimizer, strategies, device: torch.device
                ) -> tuple[np.ndarray, torch.Tensor]:
    """Every run's new population: [runs, popsize, n] float64 for the optimizer, and flat
    [runs * popsize, n] float32 on ``device`` for the simulator."""
    genomes = optimizer.ask(strategies)
    flat = torch.as_tensor(genomes.reshape(-1, genomes.shape[-1]), dtype=torch.float32,
                           device=device)
    return genomes, flat


def first_population(es, n: int, seed: int, runs: int,
                     device: torch.device | str = "cpu") -> tuple[np.ndarray, torch.Tensor]:
    """What a fresh start of ``es`` asks first: ``ask_genomes`` of a new state."""
    optimizer = make_optimizer(es)
    return ask_genomes(optimizer, optimizer.start(n, seed, runs), torch.device(device))


@dataclass
class Result:
    """What ``evolve`` returns: the run folder, each run's best fitness and genome so far,
    the counts, and the condition it evolved in (for pictures and further evaluation)."""

    folder: RunFolder
    best_so_far: list[float]
    best_genome: list[np.ndarray]
    generations: int
    evaluations: int
    condition: Condition                 # what the runs were evaluated in
    run_embeddings: list | None = None   # each run's last embedding, after online refits
    best_embeddings: list | None = None  # each run's embedding when its best genome scored
    generations_run: int = 0             # of them, evaluated by this call (0: it was done)


def evolve(cfg, out_dir: Path, show_progress: bool | None = None) -> Result:
    """Evolve ``runs`` runs of one condition into the run folder ``out_dir``.

    Collects the readings and fits the embedding (through the cache), then runs the
    generations from the folder's checkpoint, or from its fitness record, or from the start,
    until every run has ``max_evals`` evaluations; a folder that has them returns at once.

    Parameters
    ----------
    cfg : RunSpec, or a config it is built from
        The run (``evolution.spec.RunSpec``), or the app's config it is built from
        (``embedrl.config.compose([...])``, or Hydra's in ``python -m embedrl``): checked
        first, a ``UserError`` naming a bad value.
    out_dir : Path
        The run folder: ``metrics.csv``, ``fitness.npy``, ``best_genomes.csv``, the
        checkpoint (docs/run_folders.md). Locked while it runs.
    show_progress : bool, optional
        A progress bar (default: when stderr is a terminal).

    Returns
    -------
    Result
    """
    spec = RunSpec.from_config(cfg)            # every value checked, the config read once
    condition = Condition.from_config(spec)    # stage 1 and 2, shared through the cache
    folder = RunFolder(out_dir)
    with folder.locked():
        folder.prepare(spec.config)
        return run_generations(spec, folder, condition, show_progress)


def run_generations(spec: RunSpec, folder: RunFolder, condition: Condition,
                    show_progress: bool | None) -> Result:
    """From the folder's checkpoint (or the start) until every run has ``max_evals``."""
    device, policy, embedding = torch.device(spec.device), condition.policy, condition.embedding
    runs, max_evals, online = spec.runs, spec.max_evals, spec.online.mode
    optimizer = make_optimizer(spec.es)
    state = folder.load()                  # the last checkpoint, if any
    if state is None:
        recorded = folder.fitness_record()  # a committed round keeps only this
        if recorded is None:
            folder.forget_metrics()
        strategies = optimizer.start(policy.n_params, spec.seed, runs)
        state = RunState.start(strategies=strategies, runs=runs, n_params=policy.n_params,
                               x0=spec.es["x0"])
        if recorded is not None:
            replay(optimizer, state, recorded, spec, folder)
    wanted = spec.portable
    made_by = {"commit": code_version(), "laps": condition.engine.laps,
               "portable": "true" if wanted else "false"}
    note = folder.check_portable(state.provenance, wanted)
    if note and state.evaluations < max_evals:
        log.warning(note)
    logger = make_logger(spec.logger, spec.config, folder.path) \
        if state.evaluations < max_evals else None
    popsize = optimizer.popsize(policy.n_params)
    total_generations = math.ceil(max_evals / popsize)
    progress = Progress(total_generations, state.generation, show_progress)
    started_at = state.generation
    if online != "off" and state.best_embeddings is None:
        state.best_embeddings = [None] * runs   # every best so far: the fitted embedding
    if state.evaluations < max_evals:
        folder.note_machine(state.generation + 1)   # which machine computes from here on

    while state.evaluations < max_evals:
        t0 = time.perf_counter()
        genomes, flat = ask_genomes(optimizer, state.strategies, device)
        refit_now = online != "off" and (state.generation + 1) % spec.online.every == 0
        worlds = condition.arenas(state.generation + 1)     # one, or k drawn for it
        results = [evaluate_runs(flat, state.embeddings or [embedding],
                                 condition.with_arena(arena), spec, refit_now,
                                 state.generation + 1) for arena in worlds]
        fitness = _summed([torch.cat([r.fitness for r in world]).numpy().reshape(
            runs, popsize) for world in results])       # summed over worlds and starts
        successes = _summed([torch.cat([r.reached for r in world]).sum(dim=1).numpy().reshape(
            runs, popsize) for world in results])

        rows = []
        sigmas = tell(optimizer, state, genomes, fitness)
        for r in range(runs):
            best = int(np.argmax(fitness[r]))
            rows.append({"run": r, "generation": state.generation,
                         "evaluations": state.evaluations, "best": fmt(fitness[r, best]),
                         "mean": fmt(fitness[r].mean()), "worst": fmt(fitness[r].min()),
                         "best_so_far": fmt(state.best_so_far[r]), "sigma": fmt(sigmas[r]),
                         "successes": int(successes[r, best])})
        note_provenance(state.provenance, state.generation, made_by)
        if refit_now:
            state.embeddings = refit_runs(list(zip(worlds, results, strict=True)),
                                          state.embeddings or [embedding] * runs,
                                          state, condition, spec, online)
        state.csv_bytes = folder.append_rows(rows)
        folder.save(state)
        steps_per_s = sum(r.episodes.robot_steps for world in results for r in world) / (
            time.perf_counter() - t0)
        progress.update(state, float(np.mean(state.best_so_far)), steps_per_s)
        log_generation(logger, rows, steps_per_s)

    progress.close()
    close_logger(logger)
    folder.mark_finished(state)           # the next start answers from it (app.main)
    return Result(folder=folder, best_so_far=state.best_so_far,
                  best_genome=state.best_genome, generations=state.generation,
                  evaluations=state.evaluations, condition=condition,
                  run_embeddings=state.embeddings, best_embeddings=state.best_embeddings,
                  generations_run=state.generation - started_at)


def note_provenance(rows: list[dict], generation: int, made_by: dict) -> None:
    """Generation ``generation`` was evaluated by ``made_by`` (commit, laps): extends the
    last row of ``rows`` when it is the same code, else starts a row."""
    last = rows[-1] if rows else None
    if last is not None and all(last.get(k) == v for k, v in made_by.items()) \
            and last["last_generation"] == generation - 1:
        last["last_generation"] = generation
    else:
        rows.append({"first_generation": generation, "last_generation": generation, **made_by})


def tell(optimizer: Optimizer, state: RunState, genomes: np.ndarray, fitness: np.ndarray
         ) -> np.ndarray:
    """One generation's fitness [runs, popsize] to every run's optimizer, and the best so far
    updated; returns each run's step size after it.  The loop and ``replay`` share it, so a
    replayed run is the run itself."""
    state.generation += 1
    state.evaluations += fitness.shape[1]
    if state.fitness is not None:
        state.fitness.append(np.array(fitness, dtype=np.float64))
    state.strategies = optimizer.tell(state.strategies, genomes, fitness)
    for r in range(fitness.shape[0]):
        best = int(np.argmax(fitness[r]))
        if fitness[r, best] > state.best_so_far[r]:
            state.best_so_far[r] = float(fitness[r, best])
            state.best_genome[r] = genomes[r, best].copy()
            if state.best_embeddings is not None:
                # with online refits: the embedding it scored under (None: the fitted one),
                # kept before this generation's refit replaces it; its policy is the genome
                # read through that, not through a later refit
                state.best_embeddings[r] = None if state.embeddings is None \
                    else state.embeddings[r]
    return optimizer.sigma(state.strategies)


def replay(optimizer: Optimizer, state: RunState, recorded: np.ndarray, spec: RunSpec,
           folder: RunFolder) -> None:
    """Rebuild a run's state from its fitness record [generations, runs, popsize] alone:
    ask each generation's genomes, tell the recorded fitness (no simulation; every optimizer
    here asks a deterministic function of its seed and what it was told).  metrics.csv is cut to the
    replayed generations, so the run continues exactly where the record ends."""
    popsize = optimizer.popsize(len(state.best_genome[0]))
    # A finished online run (a committed round keeps no checkpoint) needs no embedding to
    # go on with: its record alone gives its best genomes back.
    if spec.online.mode != "off" and len(recorded) * popsize < spec.max_evals:
        raise UserError(f"{folder.path} has no checkpoint.pkl: a run with online={spec.online.mode}"
                        " refits its embeddings from its robots' paths and cannot be continued "
                        "from fitness.npy")
    if recorded.shape[1:] != (spec.runs, popsize):
        raise UserError(f"{folder.fitness} records {recorded.shape[1]} runs of population "
                        f"{recorded.shape[2]}, but the config asks for {spec.runs} of {popsize}")
    for fitness in recorded:
        tell(optimizer, state, optimizer.ask(state.strategies), fitness)
    state.csv_bytes = folder.cut_metrics(len(recorded) * spec.runs)
    state.provenance = folder.read_provenance(len(recorded))
    log.info("replayed %d generations from %s", len(recorded), folder.fitness.name)


def evaluate_runs(flat, embeddings, condition, spec: RunSpec, record, generation):
    """One batch while the runs share an embedding; one per run once online refits gave
    each its own.  ``record`` keeps the poses (the refits sample readings from them); the
    sonar faults of ``spec.faults`` are drawn from each episode's indices (``generation``:
    the one being evaluated)."""
    faults = spec.faults
    keys = None
    S = condition.arena.starts.shape[0]
    if faults.active:
        keys = fault_keys(spec.seed, generation, spec.runs, flat.shape[0] // spec.runs, S,
                          flat.device)
    if len(embeddings) == 1:
        return [condition.with_embedding(embeddings[0]).evaluate(
            flat, record=record, faults=faults, fault_keys=keys)]
    per_run = flat.shape[0] // len(embeddings)
    robots = per_run * S
    return [condition.with_embedding(emb).evaluate(
                flat[r * per_run:(r + 1) * per_run], record=record, faults=faults,
                fault_keys=None if keys is None else keys[r * robots:(r + 1) * robots])
            for r, emb in enumerate(embeddings)]


def refit_runs(worlds, embeddings, state, condition, spec: RunSpec, mode):
    """Each run's embedding refitted on readings its robots saw this generation; worlds:
    (arena, its evaluations) of each world the generation ran in, which give the fresh
    readings in equal shares (the first the remainder), each cast in its own world."""
    fresh_total = int(spec.online.fresh)
    shares = [fresh_total // len(worlds)] * len(worlds)
    shares[0] += fresh_total - sum(shares)
    paths = [_per_run_paths(results, len(embeddings)) for _, results in worlds]
    new = []
    for r, emb in enumerate(embeddings):
        draw = np.random.default_rng(refit_stream(spec.seed, r, state.generation, 0))
        fresh = torch.cat([sample_readings(trajectory, steps, arena, spec.sensors,
                                           condition.physics, share, draw)
                           for (arena, _), (trajectory, steps), share
                           in zip(worlds, [p[r] for p in paths], shares, strict=True)])
        done = refit(emb, fresh, mode, refit_stream(spec.seed, r, state.generation, 1))
        new.append(done.embedding)
        state.online_rows.append({"run": r, "generation": state.generation, **done.row})
        log.info("refit run %d after generation %d: %d fresh readings, images moved %.4f "
                 "(%.4f after alignment)", r, state.generation, done.row["fresh"],
                 done.row["moved_before"], done.row["moved_after"])
    return new


def _summed(arrays: list[np.ndarray]) -> np.ndarray:
    """Elementwise sum in list order (one array: itself, bit for bit)."""
    total = arrays[0]
    for a in arrays[1:]:
        total = total + a
    return total


def _per_run_paths(results, runs):
    """(trajectory [T + 1, robots, 3], steps [robots]) of each run's robots, from one
    evaluation per run or one shared batch (robots of run r are a contiguous block)."""
    if len(results) == runs:
        return [(ev.episodes.trajectory, ev.episodes.steps) for ev in results]
    episodes = results[0].episodes
    n = episodes.steps.shape[0] // runs
    return [(episodes.trajectory[:, r * n:(r + 1) * n], episodes.steps[r * n:(r + 1) * n])
            for r in range(runs)]


class Progress:
    """A tqdm bar on a terminal; plain log lines otherwise (cluster logs, CI)."""

    def __init__(self, total: int, done: int, show: bool | None):
        self.tty = sys.stderr.isatty() if show is None else show
        self.bar = None
        if self.tty:
            self.bar = tqdm(total=total, initial=done, unit="gen", dynamic_ncols=True,
                            desc="evolving")
        elif done:
            log.info("resuming after generation %d of %d", done, total)
        self.total = total

    def update(self, state: RunState, best_so_far: float, steps_per_s: float) -> None:
        if self.bar is not None:
            self.bar.set_postfix(evals=state.evaluations, best=f"{best_so_far:.4f}",
                                 steps_s=f"{steps_per_s:.2e}", refresh=False)
            self.bar.update(1)
        else:
            log.info("generation %d/%d  evaluations %d  best so far (mean over runs) %.4f  "
                     "robot-steps/s %.3g", state.generation, self.total,
                     state.evaluations, best_so_far, steps_per_s)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
