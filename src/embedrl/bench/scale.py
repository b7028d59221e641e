"""``python -m embedrl.bench scale``: how the cost grows with the sonars and the readings.

Two axes through the paper's point (72 sonars, 3,000 readings): the sonar count (6 to 360,
every one a divisor of a 360-sonar collection, ``collect.sensors=360``) at 3,000 readings,
and the training readings (1,000 to 30,000) at 72 sonars.  At each point, for Isomap and
Kernel PCA to 2 dims, exact (scikit-learn's dense fits, up to ``--exact-max`` readings) and
approximate (``embedding.method=landmark`` / ``nystroem``, 1,000 landmarks):

- **fit**: seconds, and the peak resident memory of a process that collects the readings
  and fits, measured from outside it (``os.wait4``'s ``ru_maxrss``: the import of torch
  and scikit-learn alone is about 0.4 GB of it);
- **translation**: microseconds per reading of the paper's translation (its exact nearest
  pair, a scan of every training reading) on 2,048 fresh readings;
- **generation**: seconds of the fast loop's generation at CMA-ES's start and after
  ``--after`` evaluations (``--runs`` runs, two_obstacles), for the reductions and for the
  IBP over the raw readings (which has no readings axis); and of that late generation,
  the optimizer's own ask and tell (``es_after_s``: full CMA-ES in ``genes`` dimensions).

The table is printed and written to ``--out`` (scale.csv), with a log-log figure
(scale.png) and the fitted exponent of each curve (the slope of log cost on log size,
least squares: 1 is linear, 2 quadratic), in scale_exponents.csv.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from embedrl.cache import cached, csv_text
from embedrl.config import UserError, compose
from embedrl.evolution.engine import Engine
from embedrl.evolution.optimizers import make_optimizer
from embedrl.evolution.spec import RunSpec
from embedrl.paths import code_version

SENSORS = (6, 24, 72, 120, 360)
READINGS = (1000, 3000, 10000, 30000)
FITS = {"isomap": ("exact", "landmark"), "kpca": ("exact", "nystroem")}
COLUMNS = ["axis", "embedding", "method", "sensors", "readings", "genes", "fit_s", "peak_gb",
           "translate_us", "generation_start_s", "generation_after_s", "es_after_s", "commit"]


def overrides(embedding: str, method: str, sensors: int, readings: int) -> list[str]:
    full = 72 if 72 % sensors == 0 else 360
    pool = max(30_000, readings)
    out = [f"embedding={embedding}", f"sensors={sensors}", f"collect.sensors={full}",
           f"collect.n_d={readings}", f"collect.pool={pool}", "arena=two_obstacles"]
    if embedding != "identity":
        out += ["dim=2", f"embedding.method={method}"]
    return out


def child(task: dict) -> dict:
    """In a process of its own: ``fit`` collects and fits (through the cache); ``run`` times
    the translation and generations of a fitted condition."""
    # lazy: torch, loaded only here
    import torch

    cfg = compose(task["overrides"] + [f"runs={task['runs']}"])
    if task["kind"] == "fit":   # its own fit (a cached one's time is another's), then cached
        # lazy: these load torch, numba, scipy; this module does not
        from embedrl.embedding.collect import collect_readings, readings_for
        from embedrl.embedding.fitted import key_parts, readings_digest
        from embedrl.embedding.stage import build_embedding
        spec = RunSpec.from_config(cfg)
        readings = readings_for(collect_readings(spec.collect, spec.sim), spec.sensors)
        embedding = build_embedding(spec.embedding, spec.source).fit(readings)
        parts = key_parts(embedding, readings_digest(readings), list(readings.shape))
        cached("embeddings", parts, lambda: embedding)
        return {"fit_s": float(embedding.fit_seconds_)}
    # lazy: these load torch, numba, scipy; this module does not
    from embedrl.bench.embed import queries
    from embedrl.evolution.condition import Condition
    from embedrl.evolution.loop import ask_genomes
    condition = Condition.from_config(cfg)
    out = {}
    if cfg.embedding.get("method") is not None:           # a reduction: its translation
        # lazy: bench.timing loads torch; this module does not
        from embedrl.bench.timing import best_time
        q = queries(2048, sensors=int(cfg.sensors))
        seconds = best_time(lambda: condition.embedding.transform(q), repeat=3)
        out["translate_us"] = seconds / len(q) * 1e6
    optimizer = make_optimizer(cfg.es)
    strategies = optimizer.start(condition.policy.n_params, cfg.seed, cfg.runs)
    warm = torch.full((1, condition.policy.n_params), float(cfg.es.x0))
    condition.evaluate(warm, engine=Engine(kind="fast"))     # compile before timing
    popsize, evaluations = optimizer.popsize(condition.policy.n_params), 0
    out["genes"] = condition.policy.n_params
    while True:
        t0 = time.perf_counter()
        genomes, flat = ask_genomes(optimizer, strategies, torch.device("cpu"))
        asked = time.perf_counter() - t0
        t0 = time.perf_counter()
        fitness = condition.evaluate(flat, engine=Engine(kind="fast")).fitness
        seconds = time.perf_counter() - t0
        out.setdefault("generation_start_s", seconds)
        t0 = time.perf_counter()
        strategies = optimizer.tell(strategies, genomes, fitness.numpy().reshape(cfg.runs, -1))
        told = time.perf_counter() - t0
        if evaluations >= task["after"]:   # the optimizer's own ask and tell, all runs
            out.update(generation_after_s=seconds, es_after_s=asked + told)
            return out
        evaluations += popsize


def measure(task: dict) -> dict:
    """Run ``task`` in a child process: its answer and its peak resident memory (GB)."""
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    proc = subprocess.Popen([sys.executable, "-m", "embedrl.bench.scale", "--child",
                             json.dumps(task)], stdout=subprocess.PIPE, env=env, text=True)
    out = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        return {"error": f"exit {proc.returncode}"}
    answer = json.loads(out.strip().splitlines()[-1])
    return {**answer, "peak_gb": usage.ru_maxrss / 2**20}          # ru_maxrss: KiB


def points(sensors, readings, at_sensors=72, at_readings=3000) -> list[tuple[str, int, int]]:
    """The sonar axis at ``at_readings``, the readings axis at ``at_sensors`` (their
    crossing once, on the sonar axis)."""
    return [("sonars", s, at_readings) for s in sensors] + [
        ("readings", at_sensors, n) for n in readings
        if not (n == at_readings and at_sensors in sensors)]


def bench(sensors=SENSORS, readings=READINGS, runs=10, after=100, exact_max=10_000,
          at_sensors=72, at_readings=3000, embeddings=tuple(FITS), progress=print) -> list[dict]:
    commit, rows = code_version(), []

    def add(row: dict) -> None:
        rows.append({**row, "commit": commit})
        progress(_line(row))

    for axis, s, n in points(sensors, readings, at_sensors, at_readings):
        for embedding in embeddings:
            timed = False       # exact or approximate images: the same work a generation
            for method in FITS[embedding]:
                if method == "exact" and n > exact_max:
                    continue
                row = _row(axis, embedding, method, s, n, runs, after, run=not timed)
                timed = timed or "error" not in row
                add(row)
        if axis == "sonars":
            add(_row(axis, "identity", "", s, n, runs, after, fit=False))
    return rows


def _row(axis, embedding, method, sensors, readings, runs, after, fit=True, run=True) -> dict:
    """One row: the fit's time and peak memory (``fit``), then the generations' times
    (``run``, unless the fit failed); a row's peak is only its fit's."""
    task = {"overrides": overrides(embedding, method, sensors, readings), "runs": runs,
            "after": after}
    row = {"axis": axis, "embedding": embedding, "method": method, "sensors": sensors,
           "readings": readings if fit else ""}
    if fit:
        row.update(measure({**task, "kind": "fit"}))
    if run and "error" not in row:
        timing = measure({**task, "kind": "run"})
        timing.pop("peak_gb", None)
        row.update(timing)
    return row


def _line(row: dict) -> str:
    return "  " + ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}"
                            for k, v in row.items())


FIT_COSTS = ("fit_s", "peak_gb")
# what a fitted embedding's images cost, exact or approximate alike (the bench times them
# once a point, on the first fit it measured): one curve an embedding
RUN_COSTS = ("translate_us", "generation_start_s", "generation_after_s", "es_after_s")


def curves(rows: list[dict], at: tuple[int, int] = (72, 3000)) -> dict:
    """(axis, embedding, method, cost) -> sorted [(size, cost)]: each axis's own rows and
    the crossing ``at`` (sonars, readings), kept on the sonar axis; the run costs under
    method "" (any fit)."""
    out = {}
    for axis, size in (("sonars", "sensors"), ("readings", "readings")):
        for r in rows:
            if not (r["axis"] == axis or (int(r["sensors"]), _int(r["readings"])) == at):
                continue
            if r[size] in ("", None):
                continue
            for cost in FIT_COSTS + RUN_COSTS:
                if r.get(cost) in (None, "") or float(r[cost]) <= 0:
                    continue
                method = r["method"] if cost in FIT_COSTS else ""
                out.setdefault((axis, r["embedding"], method, cost), []).append(
                    (float(r[size]), float(r[cost])))
    return {k: sorted(v) for k, v in out.items()}


def _int(value):
    return int(value) if value not in ("", None) else None


def exponents(rows: list[dict], at: tuple[int, int] = (72, 3000)) -> list[dict]:
    """The slope of log(cost) on log(size) for each curve with three sizes or more."""
    out = []
    for (axis, embedding, method, cost), xy in curves(rows, at).items():
        if len({x for x, _ in xy}) >= 3:
            x, y = np.log(np.array(xy)).T
            out.append({"axis": axis, "embedding": embedding, "method": method, "cost": cost,
                        "points": len(xy), "exponent": float(np.polyfit(x, y, 1)[0])})
    return out


def figure(rows: list[dict], fits: list[dict], commit: str, at: tuple[int, int] = (72, 3000)):
    # lazy: matplotlib, loaded only here
    import matplotlib.pyplot as plt
    costs = [("fit_s", "fit (s)"), ("peak_gb", "peak resident memory (GB)"),
             ("translate_us", "translation (us / reading)"),
             ("generation_after_s", "generation after 100 evals (s)")]
    fig, axes = plt.subplots(2, len(costs), figsize=(4 * len(costs), 7), squeeze=False)
    slope = {(f["axis"], f["embedding"], f["method"], f["cost"]): f["exponent"] for f in fits}
    lines = curves(rows, at)
    for i, (axis, size) in enumerate((("sonars", "sensors"), ("readings", "readings"))):
        for j, (cost, label) in enumerate(costs):
            ax = axes[i][j]
            for key, xy in sorted(lines.items()):
                if key[0] != axis or key[3] != cost:
                    continue
                k = slope.get(key)
                name = f"{key[1]} {key[2]}".strip()
                ax.loglog(*zip(*xy, strict=True), "o-",
                          label=name + (f" (slope {k:.2f})" if k is not None else ""))
            ax.set_xlabel(size)
            ax.set_title(label, fontsize=9)
            ax.legend(fontsize=6)
            ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"How the cost grows: sonars at {at[1]} readings (top), readings at {at[0]} "
                 f"sonars (bottom); bench scale at {commit}", fontsize=10)
    fig.tight_layout()
    return fig


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m embedrl.bench scale", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sensors", default=",".join(map(str, SENSORS)))
    ap.add_argument("--readings", default=",".join(map(str, READINGS)))
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--after", type=int, default=100, help="evaluations before the late "
                    "generation is timed")
    ap.add_argument("--embeddings", default=",".join(FITS), help="of " + ", ".join(FITS))
    ap.add_argument("--at-sensors", type=int, default=72, help="the readings axis' sonars")
    ap.add_argument("--at-readings", type=int, default=3000, help="the sonar axis' readings")
    ap.add_argument("--exact-max", type=int, default=10_000,
                    help="the most readings the exact fits are measured at")
    ap.add_argument("--out", type=Path, default=None, help="a folder for scale.csv, "
                    "scale_exponents.csv and scale.png (docs/scale keeps the committed ones)")
    ap.add_argument("--from", dest="source", type=Path, default=None, help="a scale.csv "
                    "written before: its exponents and figure again, nothing measured")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(json.loads(args.child))))
        return
    # lazy: bench.timing loads torch; this module does not
    from embedrl.bench.timing import table
    try:
        sensors = [int(v) for v in args.sensors.split(",")]
        readings = [int(v) for v in args.readings.split(",")]
    except ValueError:
        raise UserError(f"--sensors {args.sensors!r} / --readings {args.readings!r}: expected "
                        "comma lists of integers (6,24,72 / 1000,3000)") from None
    bad = [s for s in sensors + [args.at_sensors] if s < 1 or 360 % s]
    if bad:
        raise UserError(f"--sensors {bad[0]}: expected divisors of 360")
    embeddings = args.embeddings.split(",")
    if not set(embeddings) <= set(FITS):
        raise UserError(f"--embeddings {args.embeddings!r}: expected some of "
                        f"{', '.join(FITS)}")
    at = (args.at_sensors, args.at_readings)
    if args.source:
        if not args.source.is_file():
            raise UserError(f"--from {args.source}: no such file (a scale.csv of --out)")
        with open(args.source, newline="") as f:
            rows = list(csv.DictReader(f))
    else:
        print(f"scale bench: {args.runs} runs, late generation after {args.after} "
              f"evaluations, exact fits up to {args.exact_max} readings", flush=True)
        rows = bench(sensors, readings, args.runs, args.after, args.exact_max, *at,
                     embeddings, progress=lambda line: print(line, flush=True))
    commit = rows[0].get("commit") if rows else None
    fits = exponents(rows, at)
    print(table(rows, COLUMNS))
    print()
    print(table(fits, ["axis", "embedding", "method", "cost", "points", "exponent"]))
    if args.out:
        # lazy: report.draw loads matplotlib, torch; this module does not
        from embedrl.report.draw import save
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "scale.csv").write_text(csv_text(rows, COLUMNS + ["error"]))
        (args.out / "scale_exponents.csv").write_text(
            csv_text(fits, ["axis", "embedding", "method", "cost", "points", "exponent"]))
        save(figure(rows, fits, commit or "?", at), args.out / "scale.png")
        print(f"wrote {args.out}/scale.csv, scale_exponents.csv, scale.png")


if __name__ == "__main__":
    main()
