"""What a run folder holds, written so that a killed run resumes and loses nothing.

Order of writes each generation: append the generation's rows to ``metrics.csv`` (and
fsync), then ``fitness.npy``, then replace ``checkpoint.pkl`` atomically; the checkpoint
records the CSV's length.  On resume the CSV is cut back to that length, so rows of a
generation that was written but not checkpointed are recomputed, identically, instead of
duplicated.

``fitness.npy`` [generations, runs, popsize] (float64) is every fitness the optimizer was
told.  Its state is a deterministic function of it (each run draws from a stream of its
own), so a folder without ``checkpoint.pkl`` (a few hundred KB to 2 MB) resumes by
replaying it: ask, tell the recorded fitness, no simulation (``loop.replay``).  That is
what a committed round keeps (``results/``): metrics.csv, best_genomes.csv, config.yaml,
fitness.npy and provenance.csv, 3 to 160 KB a job.

``done.json``, written last once a run has its ``max_evals``, says so without the checkpoint:
its evaluations, each run's best, the provenance rows and the SHA-256 the checkpoint
records of itself.  A run
found done is answered from it (``RunFolder.finished``) without loading torch or the
optimizer's library, and so is a continuation refused for its portable mode; where the
checkpoint or metrics.csv is not the one it names (a continuation killed part way), the run
is looked at whole, as before.

``provenance.csv`` says which code evaluated which generations (first, last, commit, lap
skipping): a run may be continued by a later commit, and a replay keeps every recorded
generation as it was.  Generations recorded before it existed read ``unrecorded``.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from embedrl import portable
from embedrl.cache import atomic_write_bytes, csv_text, digest, dumps, loads
from embedrl.config import UserError, config_yaml, read_yaml_config
from embedrl.evolution.legacy import (
    CheckpointUnpickler,
    upgrade_config,
    upgrade_provenance,
    upgrade_state,
)
from embedrl.evolution.state import RunState

COLUMNS = ["run", "generation", "evaluations", "best", "mean", "worst", "best_so_far", "sigma",
           "successes"]
PROVENANCE_COLUMNS = ["first_generation", "last_generation", "commit", "laps", "portable"]
CHECKPOINT_VERSION = 1
FINISHED_VERSION = 1
# keys that may change between a run and its resumption (a larger budget continues it)
# objective (what the run returns) and logger (where its numbers also go): not what it is
# portable: checked on its own (RunFolder.check_portable: a portable run stays portable)
RESUMABLE_CHANGES = {"max_evals", "objective", "logger", "portable"}
# engine keys that change how fast a generation is evaluated, not which run it is: lap
# skipping keeps every outcome and recorded generations replay as they were (laps.py), so a
# run may continue with it on or off (provenance.csv says which generations had which)
RESUMABLE_ENGINE_KEYS = {"laps", "lap_fire_margin"}


def config_difference(old: dict, new: dict) -> list[str]:
    """Top-level keys in which two resolved configs differ as runs: those that make one
    folder's run another's (``max_evals`` only extends a run)."""
    ignored = set(RESUMABLE_CHANGES)
    old, new = upgrade_config(old), upgrade_config(new)
    old, new = _without_engine_speed(old), _without_engine_speed(new)
    if old.get("embedding") == new.get("embedding"):
        ignored.add("dim")  # only the embedding uses dim (identity ignores it)
    return sorted(k for k in set(old) | set(new) if k not in ignored and old.get(k) != new.get(k))


def _without_engine_speed(config: dict) -> dict:
    engine = config.get("engine")
    if not isinstance(engine, dict):
        return config
    return {**config, "engine": {k: v for k, v in engine.items()
                                 if k not in RESUMABLE_ENGINE_KEYS}}


@dataclass(frozen=True)
class Finished:
    """A finished run as its folder's ``done.json`` holds it: what ``evolve`` would return
    of it (the counts, each run's best fitness) and its provenance rows."""

    evaluations: int
    generation: int
    best_so_far: list[float]
    provenance: list[dict]


class RunFolder:
    """metrics.csv, checkpoint.pkl, best_genomes.csv and config.yaml of one experiment."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.metrics = self.path / "metrics.csv"
        self.checkpoint = self.path / "checkpoint.pkl"
        self.genomes = self.path / "best_genomes.csv"
        self.config = self.path / "config.yaml"
        self.fitness = self.path / "fitness.npy"
        self.provenance = self.path / "provenance.csv"
        self.done = self.path / "done.json"

    def prepare(self, config: Mapping) -> None:
        """Create the folder (or check it can be written), check a resumed folder's config
        against ``config`` (a run spec's, resolved) and write it."""
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            probe = self.path / ".write-test"
            probe.write_text("ok")
            probe.unlink()
        except OSError as exc:
            raise UserError(f"output folder {self.path} is not writable ({exc.strerror}); "
                            "choose another with hydra.run.dir=PATH") from None
        resolved = dict(config)
        if self.config.is_file() and (self.checkpoint.is_file() or self.fitness.is_file()):
            old = read_yaml_config(self.config)
            diff = config_difference(old, resolved)
            if diff:
                raise UserError(f"output folder {self.path} holds a run of another config "
                                f"(differs in: {', '.join(diff)}); resume it with its own "
                                "settings, or choose another folder with hydra.run.dir=PATH")
        atomic_write_bytes(self.config, config_yaml(resolved).encode())

    @contextlib.contextmanager
    def locked(self):
        """Hold the folder for one process: a second job of the same condition (say,
        identity swept over dims it ignores) waits, then finds the run done."""
        self.path.mkdir(parents=True, exist_ok=True)
        try:
            # lazy: fcntl is POSIX's
            import fcntl
        except ImportError:
            yield
            return
        with open(self.path / ".lock", "a") as handle:
            fcntl.flock(handle, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(handle, fcntl.LOCK_UN)

    def load(self) -> RunState | None:
        """The last checkpoint, with metrics.csv cut back to match it; None where there is
        none (the loop then replays ``fitness_record``, or starts afresh)."""
        if not self.checkpoint.is_file():
            return None
        try:
            saved = loads(self.checkpoint.read_bytes(), CheckpointUnpickler)
            if saved.get("version") != CHECKPOINT_VERSION:
                raise ValueError(f"version {saved.get('version')}")
        except Exception as exc:
            raise self._damaged(exc) from None
        size = saved["csv_bytes"]
        if not self.metrics.is_file() or self.metrics.stat().st_size < size:
            raise UserError(f"{self.metrics} is shorter than its checkpoint records; delete "
                            f"{self.checkpoint} to start this run again")
        with open(self.metrics, "r+b") as f:
            f.truncate(size)
        return upgrade_state(saved, self.read_provenance)

    def _damaged(self, exc: Exception) -> UserError:
        return UserError(f"checkpoint {self.checkpoint} is damaged ({exc}); delete it to "
                         "start this run again (metrics.csv is kept)")

    def mark_finished(self, state: RunState) -> None:
        """Write ``done.json`` for ``state``, the run's last checkpointed state (after the
        checkpoint: a kill between them leaves a folder looked at whole next time)."""
        if not self.checkpoint.is_file():      # a replay that ran nothing: no checkpoint
            return
        mark = {"version": FINISHED_VERSION, "evaluations": state.evaluations,
                "generation": state.generation, "csv_bytes": state.csv_bytes,
                "best_so_far": [float(x) for x in state.best_so_far],
                "provenance": state.provenance,
                "checkpoint_sha256": digest(self.checkpoint.read_bytes())}
        atomic_write_bytes(self.done, (json.dumps(mark, sort_keys=True) + "\n").encode())

    def finished(self) -> Finished | None:
        """The run as ``done.json`` holds it, where the folder is still the one it describes
        (the checkpoint its SHA-256 names, metrics.csv of the length it records); None
        otherwise (absent, cut short, or a continuation went on from it), and the loop then
        loads the checkpoint.  A checkpoint that fails its checksum is ``load``'s error
        here, read once.  Reads neither the checkpoint's objects nor torch."""
        try:
            mark = json.loads(self.done.read_text())
            data = self.checkpoint.read_bytes()
            size = self.metrics.stat().st_size
            done = Finished(evaluations=int(mark["evaluations"]),
                            generation=int(mark["generation"]),
                            best_so_far=[float(x) for x in mark["best_so_far"]],
                            provenance=list(mark["provenance"]))
            if mark.get("version") != FINISHED_VERSION or size != mark["csv_bytes"]:
                return None
        except (OSError, ValueError, KeyError, TypeError):   # absent or cut short: look whole
            return None
        try:
            named = digest(data)
        except ValueError as exc:
            raise self._damaged(exc) from None
        return done if named == mark["checkpoint_sha256"] else None

    def forget_metrics(self) -> None:
        """metrics.csv rows without a checkpoint or a fitness record: the first generation
        runs again."""
        if self.metrics.exists():
            self.metrics.unlink()

    def fitness_record(self) -> np.ndarray | None:
        """fitness.npy [generations, runs, popsize], if the folder has one."""
        if not self.fitness.is_file():
            return None
        try:
            record = np.load(self.fitness, allow_pickle=False)
            if record.ndim != 3:
                raise ValueError(f"shape {list(record.shape)}")
        except Exception as exc:
            raise UserError(f"{self.fitness} is damaged ({exc}); delete the folder to start "
                            "this run again") from None
        return record

    def read_provenance(self, generations: int) -> list[dict]:
        """provenance.csv's rows for the first ``generations`` (a replay), the generations it
        does not cover as ``unrecorded``."""
        rows = []
        if self.provenance.is_file():
            with open(self.provenance, newline="") as f:
                for row in csv.DictReader(f):
                    first, last = int(row["first_generation"]), int(row["last_generation"])
                    if first > generations:
                        break
                    rows.append({**row, "first_generation": first,
                                 "last_generation": min(last, generations)})
        covered = rows[-1]["last_generation"] if rows else 0
        if covered < generations:
            rows.append({"first_generation": covered + 1, "last_generation": generations,
                         "commit": "unrecorded", "laps": "unrecorded",
                         "portable": "unrecorded"})
        return upgrade_provenance(rows)

    def check_portable(self, made: list[dict], wanted: bool) -> str | None:
        """Refuse a portable run continued unpinned (its bytes would hold on one machine
        only); a run continued portable says from where on it is.  ``made``: the run's
        provenance rows so far.  Returns a note to log."""
        if not made:
            return None
        generations = made[-1]["last_generation"]
        if made[-1]["portable"] == "true" and not wanted:
            raise UserError(f"{self.path} was run with portable=true (provenance.csv); continue "
                            "it with portable=true, or copy it to continue unpinned elsewhere")
        if wanted and made[-1]["portable"] != "true":
            return (f"{self.path}: generations 1 to {generations} were computed unpinned "
                    f"(portable={made[-1]['portable']}); they continue portable from "
                    f"generation {generations + 1}, which depends on the machine that made "
                    "them (provenance.csv, machines.jsonl)")
        return None

    def note_machine(self, from_generation: int) -> None:
        """One line of machines.jsonl: the process about to compute from ``from_generation``
        (its mode, pins, CPU, the code path of each library, their versions)."""
        line = json.dumps({"from_generation": from_generation, **portable.machine()},
                          sort_keys=True)
        with open(self.path / "machines.jsonl", "a") as f:
            f.write(line + "\n")

    def cut_metrics(self, rows: int) -> int:
        """Keep the header and the first ``rows`` rows of metrics.csv; returns its length."""
        if not self.metrics.is_file():
            raise UserError(f"{self.path} has {self.fitness.name} but no {self.metrics.name}; "
                            "delete the folder to start this run again")
        with open(self.metrics, "rb") as f:
            lines = f.read().split(b"\n")
        if len(lines) < rows + 1:
            raise UserError(f"{self.metrics} has {max(len(lines) - 2, 0)} rows, fewer than the "
                            f"{rows} that {self.fitness.name} records; delete the folder to "
                            "start this run again")
        atomic_write_bytes(self.metrics, b"\n".join(lines[:rows + 1]) + b"\n")
        return self.metrics.stat().st_size

    def append_rows(self, rows: list[dict]) -> int:
        """Append rows (header first if new), fsync; returns the CSV's length in bytes."""
        new = not self.metrics.is_file() or self.metrics.stat().st_size == 0
        with open(self.metrics, "a", newline="") as f:
            f.write(csv_text(rows, COLUMNS, header=new))
            f.flush()
            os.fsync(f.fileno())
        return self.metrics.stat().st_size

    def save(self, state: RunState) -> None:
        """Write ``state``: fitness.npy, then the checkpoint, best_genomes.csv, provenance.csv
        (and online.csv after refits)."""
        if state.fitness is not None:        # None: resumed from a folder without it
            buf = io.BytesIO()
            np.save(buf, np.stack(state.fitness), allow_pickle=False)
            atomic_write_bytes(self.fitness, buf.getvalue())
        atomic_write_bytes(self.checkpoint,
                           dumps({**state.as_dict(), "version": CHECKPOINT_VERSION}))
        lines = ["run,fitness," + ",".join(f"g{i}" for i in range(len(state.best_genome[0])))]
        for r, (fit, genome) in enumerate(zip(state.best_so_far, state.best_genome,
                                              strict=True)):
            lines.append(f"{r},{fit!r}," + ",".join(repr(float(g)) for g in genome))
        atomic_write_bytes(self.genomes, ("\n".join(lines) + "\n").encode())
        if state.provenance:
            atomic_write_bytes(self.provenance,
                               csv_text(state.provenance, PROVENANCE_COLUMNS).encode())
        if state.online_rows:       # online refits: how far the images moved
            # lazy: evolution.online loads scipy, torch; this module does not
            from embedrl.evolution.online import ONLINE_COLUMNS
            rows = [",".join(ONLINE_COLUMNS)] + [
                ",".join(fmt(row[c]) if isinstance(row[c], float) else str(row[c])
                         for c in ONLINE_COLUMNS) for row in state.online_rows]
            atomic_write_bytes(self.path / "online.csv", ("\n".join(rows) + "\n").encode())


def fmt(x: float) -> str:
    """Floats in the CSV: shortest round-trip repr, so equal runs give equal bytes."""
    return repr(float(x))
