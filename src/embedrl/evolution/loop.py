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
from omegaconf import DictConfig

from embedrl.config import UserError
from embedrl.embedding import Embedding
from embedrl.embedding.stage import embedding_name, fitted_embedding, physics_of
from embedrl.evolution.checkpoint import RunFolder, fmt
from embedrl.evolution.evaluate import engine_options, evaluate, fault_keys
from embedrl.evolution.loggers import close_logger, log_generation, make_logger
from embedrl.evolution.online import online_mode
from embedrl.evolution.optimizers import Optimizer, make_optimizer

# checkpoints written before optimizers were a group pickled pycma's generator as
# embedrl.evolution.loop.SeededNormal: the name stays here so that they load
from embedrl.evolution.optimizers.pycma_es import SeededNormal  # noqa: F401
from embedrl.evolution.validate import validate
from embedrl.paths import code_version
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation
from embedrl.sim import Arena, Physics
from embedrl.sim.faults import faults_of

log = logging.getLogger("embedrl")


def ask_genomes(optimizer: Optimizer, strategies, device: torch.device
                ) -> tuple[np.ndarray, torch.Tensor]:
    """Every run's new population: [runs, popsize, n] float64 for the optimizer, and flat
    [runs * popsize, n] float32 on ``device`` for the simulator."""
    genomes = optimizer.ask(strategies)
    flat = torch.as_tensor(genomes.reshape(-1, genomes.shape[-1]), dtype=torch.float32,
                           device=device)
    return genomes, flat


def first_population(es: DictConfig, n: int, seed: int, runs: int,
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
    embedding: Embedding | None   # what the runs were evaluated with (None: raw readings)
    policy: IBP | Allocation
    arena: Arena
    physics: Physics
    run_embeddings: list | None = None   # each run's last embedding, after online refits
    generations_run: int = 0             # of them, evaluated by this call (0: it was done)


def evolve(cfg: DictConfig, out_dir: Path, show_progress: bool | None = None) -> Result:
    """Evolve ``cfg.runs`` runs of one condition into the run folder ``out_dir``.

    Collects the readings and fits the embedding (through the cache), then runs the
    generations from the folder's checkpoint, or from its fitness record, or from the start,
    until every run has ``cfg.max_evals`` evaluations; a folder that has them returns at once.

    Parameters
    ----------
    cfg : DictConfig
        The app's config (``embedrl.config.compose([...])``, or Hydra's in ``python -m
        embedrl``); checked first, a ``UserError`` naming a bad value.
    out_dir : Path
        The run folder: ``metrics.csv``, ``fitness.npy``, ``best_genomes.csv``, the
        checkpoint (docs/run_folders.md). Locked while it runs.
    show_progress : bool, optional
        A progress bar (default: when stderr is a terminal).

    Returns
    -------
    Result
    """
    validate(cfg, embedding_name(cfg))
    device = torch.device(cfg.device)
    physics = physics_of(cfg)
    arena = Arena.from_config(cfg.arena, device)
    if cfg.policy.get("kind", "ibp") == "allocation":
        # evolved sensor directions over raw readings: no collection, no embedding
        embedding, policy = None, Allocation(int(cfg.policy.k), int(cfg.policy.n_instances))
    else:
        embedding, _ = fitted_embedding(cfg)      # stage 1 and 2, shared through the cache
        policy = IBP(int(cfg.policy.n_instances), embedding.dim)
    folder = RunFolder(out_dir)
    with folder.locked():
        folder.prepare(cfg)
        return run_generations(cfg, folder, embedding, policy, arena, physics, device,
                               show_progress)


def run_generations(cfg, folder, embedding, policy, arena, physics, device,
                    show_progress) -> Result:
    """From the folder's checkpoint (or the start) until every run has ``max_evals``."""
    optimizer = make_optimizer(cfg.es)
    state = folder.load()
    if state is None or "replay" in state:
        recorded = None if state is None else state["replay"]
        state = {"generation": 0, "evaluations": 0, "csv_bytes": 0, "fitness": [],
                 # the optimizer's own state (for pycma: one strategy per run)
                 "strategies": optimizer.start(policy.n_params, cfg.seed, cfg.runs),
                 "best_so_far": [-math.inf] * cfg.runs,
                 "best_genome": [np.full(policy.n_params, float(cfg.es.x0))] * cfg.runs}
        if recorded is not None:
            replay(optimizer, state, recorded, cfg, folder)
    state.setdefault("fitness", None)     # None: a folder written before fitness.npy
    if "provenance" not in state:         # a checkpoint written before provenance.csv
        state["provenance"] = folder.read_provenance(state["generation"])
    made_by = {"commit": code_version(), "laps": str(cfg.engine.get("laps", "skip"))}
    logger = make_logger(cfg, folder.path) if state["evaluations"] < cfg.max_evals else None
    popsize = optimizer.popsize(policy.n_params)
    total_generations = math.ceil(cfg.max_evals / popsize)
    progress = Progress(total_generations, state["generation"], show_progress)
    started_at = state["generation"]
    online = online_mode(cfg)
    state.setdefault("embeddings", None)          # None: every run uses ``embedding``
    state.setdefault("online_rows", [])

    while state["evaluations"] < cfg.max_evals:
        t0 = time.perf_counter()
        genomes, flat = ask_genomes(optimizer, state["strategies"], device)
        refit_now = online != "off" and (state["generation"] + 1) % cfg.online.every == 0
        results = evaluate_runs(flat, state["embeddings"] or [embedding], arena, cfg, policy,
                                physics, refit_now, state["generation"] + 1)
        fitness = torch.cat([r.fitness for r in results]).numpy().reshape(cfg.runs, popsize)
        successes = torch.cat([r.reached for r in results]).sum(dim=1).numpy().reshape(
            cfg.runs, popsize)

        rows = []
        sigmas = tell(optimizer, state, genomes, fitness)
        for r in range(cfg.runs):
            best = int(np.argmax(fitness[r]))
            rows.append({"run": r, "generation": state["generation"],
                         "evaluations": state["evaluations"], "best": fmt(fitness[r, best]),
                         "mean": fmt(fitness[r].mean()), "worst": fmt(fitness[r].min()),
                         "best_so_far": fmt(state["best_so_far"][r]), "sigma": fmt(sigmas[r]),
                         "successes": int(successes[r, best])})
        note_provenance(state["provenance"], state["generation"], made_by)
        if refit_now:
            state["embeddings"] = refit_runs(results, state["embeddings"] or [embedding] * cfg.runs,
                                             state, arena, cfg, physics, online)
        state["csv_bytes"] = folder.append_rows(rows)
        folder.save(state)
        steps_per_s = sum(r.episodes.robot_steps for r in results) / (time.perf_counter() - t0)
        progress.update(state, float(np.mean(state["best_so_far"])), steps_per_s)
        log_generation(logger, rows, steps_per_s)

    progress.close()
    close_logger(logger)
    return Result(folder, state["best_so_far"], state["best_genome"], state["generation"],
                  state["evaluations"], embedding, policy, arena, physics, state["embeddings"],
                  state["generation"] - started_at)


def note_provenance(rows: list[dict], generation: int, made_by: dict) -> None:
    """Generation ``generation`` was evaluated by ``made_by`` (commit, laps): extends the
    last row of ``rows`` when it is the same code, else starts a row."""
    last = rows[-1] if rows else None
    if last is not None and all(last[k] == v for k, v in made_by.items()) \
            and last["last_generation"] == generation - 1:
        last["last_generation"] = generation
    else:
        rows.append({"first_generation": generation, "last_generation": generation, **made_by})


def tell(optimizer: Optimizer, state: dict, genomes: np.ndarray, fitness: np.ndarray
         ) -> np.ndarray:
    """One generation's fitness [runs, popsize] to every run's optimizer, and the best so far
    updated; returns each run's step size after it.  The loop and ``replay`` share it, so a
    replayed run is the run itself."""
    state["generation"] += 1
    state["evaluations"] += fitness.shape[1]
    if state["fitness"] is not None:
        state["fitness"].append(np.array(fitness, dtype=np.float64))
    state["strategies"] = optimizer.tell(state["strategies"], genomes, fitness)
    for r in range(fitness.shape[0]):
        best = int(np.argmax(fitness[r]))
        if fitness[r, best] > state["best_so_far"][r]:
            state["best_so_far"][r] = float(fitness[r, best])
            state["best_genome"][r] = genomes[r, best].copy()
    return optimizer.sigma(state["strategies"])


def replay(optimizer: Optimizer, state: dict, recorded: np.ndarray, cfg: DictConfig,
           folder: RunFolder) -> None:
    """Rebuild a run's state from its fitness record [generations, runs, popsize] alone:
    ask each generation's genomes, tell the recorded fitness (no simulation; every optimizer
    here asks a deterministic function of its seed and what it was told).  metrics.csv is cut to the
    replayed generations, so the run continues exactly where the record ends."""
    if online_mode(cfg) != "off":
        raise UserError(f"{folder.path} has no checkpoint.pkl: a run with online={cfg.online.mode}"
                        " refits its embeddings from its robots' paths and cannot be replayed "
                        "from fitness.npy")
    popsize = optimizer.popsize(len(state["best_genome"][0]))
    if recorded.shape[1:] != (cfg.runs, popsize):
        raise UserError(f"{folder.fitness} records {recorded.shape[1]} runs of population "
                        f"{recorded.shape[2]}, but the config asks for {cfg.runs} of {popsize}")
    for fitness in recorded:
        tell(optimizer, state, optimizer.ask(state["strategies"]), fitness)
    state["csv_bytes"] = folder.cut_metrics(len(recorded) * cfg.runs)
    state["provenance"] = folder.read_provenance(len(recorded))
    log.info("replayed %d generations from %s", len(recorded), folder.fitness.name)


def evaluate_runs(flat, embeddings, arena, cfg, policy, physics, record, generation):
    """One batch while the runs share an embedding; one per run once online refits gave
    each its own.  ``record`` keeps the poses (the refits sample readings from them); the
    sonar faults of ``cfg.faults`` are drawn from each episode's indices (``generation``:
    the one being evaluated)."""
    faults = faults_of(cfg)
    keys = None
    if faults.active:
        S = arena.starts.shape[0]
        keys = fault_keys(int(cfg.seed), generation, cfg.runs, flat.shape[0] // cfg.runs, S,
                          flat.device)
    kw = dict(record=record, faults=faults, **engine_options(cfg.engine))
    if len(embeddings) == 1:
        return [evaluate(flat, arena, int(cfg.sensors), embeddings[0], policy, physics,
                         fault_keys=keys, **kw)]
    per_run = flat.shape[0] // len(embeddings)
    robots = per_run * arena.starts.shape[0]
    return [evaluate(flat[r * per_run:(r + 1) * per_run], arena, int(cfg.sensors), emb, policy,
                     physics, fault_keys=None if keys is None
                     else keys[r * robots:(r + 1) * robots], **kw)
            for r, emb in enumerate(embeddings)]


def refit_runs(results, embeddings, state, arena, cfg, physics, mode):
    """Each run's embedding refitted on readings its robots saw this generation."""
    from embedrl.evolution.online import refit, refit_stream, sample_readings
    new = []
    for r, (emb, (trajectory, steps)) in enumerate(zip(embeddings,
                                                       _per_run_paths(results, len(embeddings)),
                                                       strict=True)):
        draw = np.random.default_rng(refit_stream(cfg.seed, r, state["generation"], 0))
        fresh = sample_readings(trajectory, steps, arena, int(cfg.sensors), physics,
                                int(cfg.online.fresh), draw)
        done = refit(emb, fresh, mode, refit_stream(cfg.seed, r, state["generation"], 1))
        new.append(done.embedding)
        state["online_rows"].append({"run": r, "generation": state["generation"], **done.row})
        log.info("refit run %d after generation %d: %d fresh readings, images moved %.4f "
                 "(%.4f after alignment)", r, state["generation"], done.row["fresh"],
                 done.row["moved_before"], done.row["moved_after"])
    return new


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
            from tqdm import tqdm
            self.bar = tqdm(total=total, initial=done, unit="gen", dynamic_ncols=True,
                            desc="evolving")
        elif done:
            log.info("resuming after generation %d of %d", done, total)
        self.total = total

    def update(self, state: dict, best_so_far: float, steps_per_s: float) -> None:
        if self.bar is not None:
            self.bar.set_postfix(evals=state["evaluations"], best=f"{best_so_far:.4f}",
                                 steps_s=f"{steps_per_s:.2e}", refresh=False)
            self.bar.update(1)
        else:
            log.info("generation %d/%d  evaluations %d  best so far (mean over runs) %.4f  "
                     "robot-steps/s %.3g", state["generation"], self.total,
                     state["evaluations"], best_so_far, steps_per_s)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
