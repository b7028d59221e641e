"""The runs of a folder, read: the jobs of a run or multirun folder and what state each is
in (``Job``, ``find_jobs``), a job's ``metrics.csv``, and the per-run rows that
``python -m embedrl.evaluate`` writes beside them (``robot_steps.csv``). Below both
``evaluate`` (which writes rows) and ``report`` (which makes tables of them), so that
neither imports the other."""

from __future__ import annotations

import csv
import itertools
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from embedrl.cache import atomic_write_bytes
from embedrl.evolution.legacy import upgrade_config
from embedrl.names import MethodId, in_paper_grid, is_condition, method_name


def read_metrics(path: Path) -> dict[int, dict[str, np.ndarray]]:
    """run -> column -> values, from a metrics.csv (a partly written last line is skipped)."""
    runs: dict[int, dict[str, list]] = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            try:
                r = int(row["run"])
                values = {k: float(v) for k, v in row.items() if k != "run"}
            except (TypeError, ValueError):
                continue  # a line cut short by a kill
            for k, v in values.items():
                runs.setdefault(r, {}).setdefault(k, []).append(v)
    return {r: {k: np.array(v) for k, v in cols.items()} for r, cols in runs.items()}


@dataclass
class Job:
    """One experiment folder: a condition (arena x method) and its runs' metrics."""

    path: Path
    arena: str
    method: str               # IBP.72, Isomap.24.2, KernelPCA.12.5, pca.24.2
    family: str               # IBP, Isomap, KernelPCA, pca
    sensors: int
    dim: int | None           # None for IBP (no reduction)
    max_evals: int
    config: dict
    metrics: dict = field(default_factory=dict)   # run -> column -> values
    status: str = "finished"  # finished | running | failed | empty
    note: str = ""
    label: str = ""           # the method, plus what tells it from jobs of the same name

    def __post_init__(self):
        self.label = self.label or self.method


def parse_method(method: str) -> tuple[str, int, int | None]:
    """``Isomap.24.2`` -> (Isomap, 24, 2); ``IBP.6`` and ``Alloc.4`` -> (family, count,
    None); a variant (``Isomap.72.2+align``, refitted online) parses as its base; a
    learner's prefix stays in the family (``PPO.IBP.72`` -> (PPO.IBP, 72, None)):
    ``names.MethodId``'s parts."""
    m = MethodId.parse(method)
    return m.learner + m.family, m.count, m.dim


def find_jobs(folder: Path) -> list[Job]:
    """Every experiment folder at or below ``folder`` (those with a resolved config.yaml)."""
    jobs = []
    for cfg_path in sorted(Path(folder).rglob("config.yaml")):
        if cfg_path.parent.name == ".hydra":
            continue
        try:
            # with the keys added since it was written, at the values its run had
            config = upgrade_config(yaml.safe_load(cfg_path.read_text()))
            method = config["method"]
            family, sensors, dim = parse_method(method)
            job = Job(cfg_path.parent, config["arena"]["name"], method, family, sensors, dim,
                      int(config.get("max_evals", 0)), config)   # PPO's budget: rl.updates
        except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
            jobs.append(Job(cfg_path.parent, "?", "?", "?", 0, None, 0, {}, status="failed",
                            note=f"unreadable config.yaml ({exc})"))
            continue
        _fill_status(job)
        jobs.append(job)
    # a job that failed before writing config.yaml still has its folder
    # (<arena>/<method>/seed<seed>, the app's layout) and our marker
    for marker in sorted(Path(folder).rglob("FAILED")):
        if not any(j.path == marker.parent for j in jobs):
            method_dir = marker.parent.parent
            jobs.append(Job(marker.parent, method_dir.parent.name, method_dir.name, "?", 0, None,
                            0, {}, status="failed", note=marker.read_text().strip()))
    _label_namesakes(jobs)
    return jobs


def _label_namesakes(jobs: list[Job]) -> None:
    """Jobs of one arena and method (a sweep over seeds, or over a key put in the folder
    name) are told apart by their folders below the one they share: ``IBP.3 [seed1]``."""
    groups: dict[tuple[str, str], list[Job]] = {}
    for j in jobs:
        groups.setdefault((j.arena, j.method), []).append(j)
    for group in groups.values():
        if len(group) > 1:
            common = Path(os.path.commonpath([j.path for j in group]))
            for j in group:
                j.label = f"{j.method} [{j.path.relative_to(common).as_posix()}]"


def _fill_status(job: Job) -> None:
    failed = job.path / "FAILED"
    metrics_path = job.path / "metrics.csv"
    if metrics_path.is_file():
        job.metrics = read_metrics(metrics_path)
    if failed.is_file():
        job.status, job.note = "failed", failed.read_text().strip()
    elif not job.metrics:
        job.status, job.note = "empty", "no generation finished yet"
    else:
        last = min(cols["evaluations"][-1] for cols in job.metrics.values())
        runs = int(job.config.get("runs", len(job.metrics)))
        if last < job.max_evals or len(job.metrics) < runs:
            job.status = "running"
            job.note = (f"{int(last)} of {job.max_evals} evaluations, "
                        f"{len(job.metrics)} of {runs} runs")


def expected_jobs(folder: Path) -> list[tuple[str, str]] | None:
    """(arena, method) pairs a Hydra multirun folder was asked for, from its multirun.yaml;
    None when the folder holds no sweep record."""
    record = Path(folder) / "multirun.yaml"
    if not record.is_file():
        return None
    cfg = yaml.safe_load(record.read_text())
    params = dict((cfg.get("hydra", {}).get("sweeper", {}) or {}).get("params") or {})
    for override in cfg.get("hydra", {}).get("overrides", {}).get("task", []) or []:
        key, _, value = override.lstrip("+").partition("=")
        if key in ("arena", "embedding", "sensors", "dim"):
            params[key] = value
    values = {k: str(params.get(k, cfg.get(k) if k in ("sensors", "dim") else None)).split(",")
              for k in ("arena", "embedding", "sensors", "dim")}
    collect = cfg.get("collect") or {}       # a reduction's name says its collection
    for key in ("seed", "sensors"):
        values[f"collect.{key}"] = str(params.get(f"collect.{key}", collect.get(
            key, 72 if key == "sensors" else 0))).split(",")
    if values["arena"] == ["None"]:
        values["arena"] = [cfg.get("arena", {}).get("name", "?")]
    if values["embedding"] == ["None"]:
        return None
    paper = bool(cfg.get("paper_grid"))
    out = []
    for arena, emb, s, d, seed, full in itertools.product(*values.values()):
        s, d = int(s), int(d)
        if (paper and not in_paper_grid(emb, s, d)) or not is_condition(emb, s, d):
            continue
        pair = (arena, method_name(emb, s, d, collection=seed, collection_sensors=full))
        if pair not in out:
            out.append(pair)
    return out


def read_steps(path: Path) -> dict[int, dict[str, np.ndarray]]:
    """run -> {"evaluations": [...], "robot_steps": [...]} of a ``robot_steps.csv``
    (``python -m embedrl.evaluate.steps`` writes it)."""
    out: dict[int, dict[str, list]] = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            cols = out.setdefault(int(row["run"]), {"evaluations": [], "robot_steps": []})
            cols["evaluations"].append(int(row["evaluations"]))
            cols["robot_steps"].append(int(row["robot_steps"]))
    return {r: {k: np.array(v) for k, v in cols.items()} for r, cols in out.items()}


# --- the per-run rows python -m embedrl.evaluate writes, and the reports read -----------

TRANSFER_COLUMNS = ["method", "arena", "run", "worlds_seed", "world", "obstacles", "fitness",
                    "goals", "bumps", "timeouts", "starts", "trained_fitness"]
ROBUSTNESS_COLUMNS = ["method", "arena", "run", "kind", "level", "fitness", "successes",
                      "draws"]


def read_transfer_rows(path: Path) -> list[dict]:
    """The rows of a ``transfer_runs.csv``: a run's best genome in one held-out world (none
    where there is no file)."""
    if not path.is_file():
        return []
    ints = {"run", "worlds_seed", "world", "obstacles", "goals", "bumps", "timeouts", "starts"}
    with open(path, newline="") as f:
        return [{k: int(v) if k in ints else v if k in ("method", "arena") else float(v)
                 for k, v in r.items()} for r in csv.DictReader(f)]


def read_robustness_rows(path: Path) -> list[dict]:
    """The rows of a ``robustness.csv``: a run's best genome at one fault level (none where
    there is no file)."""
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return [{**r, "run": int(r["run"]), "level": float(r["level"]),
                 "fitness": float(r["fitness"]), "successes": float(r["successes"]),
                 "draws": int(r["draws"])} for r in csv.DictReader(f)]


def write_rows(path: Path, rows: list[dict], columns: list[str]) -> None:
    """``rows`` as a CSV of ``columns``, atomically; a float as ``repr`` writes it (every
    bit kept: the reports round, the rows do not)."""
    lines = [",".join(columns)] + [",".join(repr(r[c]) if isinstance(r[c], float) else str(r[c])
                                            for c in columns) for r in rows]
    atomic_write_bytes(path, ("\n".join(lines) + "\n").encode())
