"""The embedding's data as a factor: how much of the runs' spread is the collection's, and
does the ranking of conditions survive another collection?

    python -m embedrl.report.collections results/collections results/paper --evals 250 \\
        --out docs/generalization

Reads every job below the folders (``Isomap.72.2`` is collection 0, ``Isomap.72.2+collect3``
collection 3; the first folder's job of a condition and collection is kept), cuts each at
``--evals``, and writes into ``--out``:

- ``collections.csv``: per arena and condition, the collections and runs, the variance of a
  run's final fitness between collections and within them (statsmodels' ``MixedLM``, REML,
  fitness ~ 1 + a random intercept per collection), the share between collections with a
  percentile bootstrap 95 % interval (collections resampled, then runs within each);
- ``collections_ranking.csv``: per arena, each collection's ranking of the conditions (by
  mean final fitness), Kendall's W over the collections with Friedman's p-value, and how many
  collections put collection 0's best condition first;
- ``collections_means.csv``: per arena, condition and collection, the runs and their mean
  final fitness with its percentile bootstrap 95 % interval (scipy's, as every report), and
  whether the collection's conditions differ at all: Kruskal-Wallis over their runs, with
  Holm's correction over the arena's collections.
"""

from __future__ import annotations

import argparse
import re
import sys
import warnings
from pathlib import Path

import numpy as np

from embedrl.config import UserError, run_cli
from embedrl.report import tables

COLUMNS = ["arena", "method", "collections", "runs", "between", "within", "share",
           "share_low", "share_high"]
RANKING_COLUMNS = ["arena", "collections", "methods", "kendall_w", "p_friedman",
                   "best_of_collection_0", "same_best", "rankings"]
MEANS_COLUMNS = ["arena", "method", "collection", "runs", "mean", "low", "high", "p_kruskal",
                 "p_holm"]
BOOTSTRAP = 200


def variance_components(fitness: list[np.ndarray]) -> tuple[float, float]:
    """(between, within) variance of the runs' values, one array per collection, from
    statsmodels' MixedLM (REML; a random intercept per collection)."""

    # lazy: pandas, loaded only here
    import pandas as pd

    # lazy: statsmodels, loaded only here
    import statsmodels.formula.api as smf
    frame = pd.DataFrame({"fitness": np.concatenate(fitness),
                          "collection": np.repeat(np.arange(len(fitness)),
                                                  [len(f) for f in fitness])})
    with warnings.catch_warnings():          # a boundary fit (no spread between) warns
        warnings.simplefilter("ignore")
        fit = smf.mixedlm("fitness ~ 1", frame, groups=frame["collection"]).fit(reml=True)
    return max(float(fit.cov_re.iloc[0, 0]), 0.0), float(fit.scale)


def share_interval(fitness: list[np.ndarray], seed: int = 0, n: int = BOOTSTRAP):
    """Percentile bootstrap 95 % interval of between / (between + within): collections
    resampled with replacement, then the runs within each."""
    rng = np.random.default_rng(seed)
    shares = []
    for _ in range(n):
        pick = rng.integers(len(fitness), size=len(fitness))
        sample = [rng.choice(fitness[i], size=len(fitness[i])) for i in pick]
        between, within = variance_components(sample)
        shares.append(between / (between + within) if between + within > 0 else 0.0)
    return float(np.percentile(shares, 2.5)), float(np.percentile(shares, 97.5))


def kendall_w(scores: np.ndarray) -> tuple[float, float]:
    """Kendall's W of the rankings of m conditions by n raters (scores [n, m], higher is
    better), and Friedman's p-value (scipy) of the same table."""
    # lazy: scipy, loaded only here
    from scipy import stats
    n, m = scores.shape
    ranks = np.vstack([stats.rankdata(-row) for row in scores])
    spread = ((ranks.sum(axis=0) - n * (m + 1) / 2) ** 2).sum()
    w = 12 * spread / (n ** 2 * (m ** 3 - m))
    p = float(stats.friedmanchisquare(*scores.T).pvalue) if m >= 3 and n >= 2 else None
    return float(w), p


def base_and_collection(method: str) -> tuple[str, int]:
    """``Isomap.72.2+collect3`` -> (``Isomap.72.2``, 3); no suffix: collection 0."""
    m = re.search(r"\+collect(\d+)", method)
    return (method.replace(m.group(0), ""), int(m.group(1))) if m else (method, 0)


def gather(folders: list[Path], evals: int) -> dict:
    """(arena, base method) -> {collection: finals [runs]} for jobs with a collection sweep."""
    # lazy: these load torch, scipy, matplotlib; this module does not
    from embedrl.report.select import cut
    from embedrl.report.summary import finals_of
    from embedrl.runs import find_jobs
    found: dict = {}
    for folder in folders:
        for job in find_jobs(folder):
            if not job.metrics:
                continue
            base, collection = base_and_collection(job.method)
            slot = found.setdefault((job.arena, base), {})
            if collection not in slot:
                slot[collection] = finals_of(cut(job, evals))
    return {k: v for k, v in found.items() if len([c for c in v if c != 0]) >= 1}


def rows(found: dict) -> tuple[list[dict], list[dict]]:
    out = []
    for (arena, method), per in sorted(found.items()):
        fitness = [per[c] for c in sorted(per)]
        between, within = variance_components(fitness)
        low, high = share_interval(fitness)
        out.append({"arena": arena, "method": method, "collections": len(fitness),
                    "runs": int(sum(len(f) for f in fitness)), "between": between,
                    "within": within, "share": between / (between + within), "share_low": low,
                    "share_high": high})
    ranking = []
    for arena in sorted({a for a, _ in found}):
        methods = sorted(m for a, m in found if a == arena)
        common = sorted(set.intersection(*(set(found[(arena, m)]) for m in methods)))
        if len(methods) < 2 or len(common) < 2:
            continue
        scores = np.array([[found[(arena, m)][c].mean() for m in methods] for c in common])
        w, p = kendall_w(scores)
        best = [methods[int(np.argmax(row))] for row in scores]
        ranking.append({"arena": arena, "collections": len(common), "methods": len(methods),
                        "kendall_w": w, "p_friedman": p, "best_of_collection_0": best[0],
                        "same_best": sum(b == best[0] for b in best),
                        "rankings": " ; ".join(
                            f"{c}: " + " > ".join(methods[i] for i in np.argsort(-row))
                            for c, row in zip(common, scores, strict=True))})
    return out, ranking


def means(found: dict) -> list[dict]:
    """A row per arena, condition and collection: the runs' mean final fitness, its
    bootstrap interval, and the collection's Kruskal-Wallis p over its conditions (Holm over
    the arena's collections)."""
    # lazy: scipy, loaded only here
    from scipy import stats as sstats

    # lazy: report.stats loads scipy; this module does not
    from embedrl.report.stats import boot_mean_ci, holm
    out = []
    for arena in sorted({a for a, _ in found}):
        methods = sorted(m for a, m in found if a == arena)
        collections = sorted({c for m in methods for c in found[(arena, m)]})
        p = {}
        for c in collections:
            groups = [found[(arena, m)][c] for m in methods if c in found[(arena, m)]]
            if len(groups) >= 2 and np.ptp(np.concatenate(groups)) > 0:
                p[c] = float(sstats.kruskal(*groups).pvalue)
        adjusted = dict(zip(p, holm(list(p.values())), strict=True))
        for method in methods:
            for c in sorted(found[(arena, method)]):
                finals = found[(arena, method)][c]
                low, high = boot_mean_ci(finals, seed=0)
                out.append({"arena": arena, "method": method, "collection": c,
                            "runs": len(finals), "mean": float(finals.mean()), "low": low,
                            "high": high, "p_kruskal": p.get(c), "p_holm": adjusted.get(c)})
    return out


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m embedrl.report.collections",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--evals", type=int, default=250)
    parser.add_argument("--out", type=Path, default=Path("docs/generalization"))
    args = parser.parse_args(argv)
    for f in args.folders:
        if not f.is_dir():
            raise UserError(f"{f} is not a folder")
    found = gather(args.folders, args.evals)
    if not found:
        raise UserError("no condition with runs of a collection other than 0 under "
                        + ", ".join(map(str, args.folders)))
    table, ranking = rows(found)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "collections.csv").write_text(tables.write_csv(
        table, COLUMNS, {"between": ".4g", "within": ".4g"}))
    (args.out / "collections_ranking.csv").write_text(
        tables.write_csv(ranking, RANKING_COLUMNS, {"p_friedman": ".4g"}))
    (args.out / "collections_means.csv").write_text(
        tables.write_csv(means(found), MEANS_COLUMNS, {"p_kruskal": ".4g", "p_holm": ".4g"}))
    print(f"wrote collections.csv, collections_ranking.csv, collections_means.csv "
          f"in {args.out}")


if __name__ == "__main__":
    sys.exit(run_cli(main))
