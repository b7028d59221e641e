"""``python -m embedrl.bench embed``: fit time of every registered embedding on the n_d
collected readings, and translation throughput at B = 1024 (72 sensors to 2 dims) against
scikit-learn's own ``Isomap.transform`` on the same data, in the same run."""

from __future__ import annotations

import argparse
import time

import torch
from omegaconf import OmegaConf

from embedrl.bench.timing import best_time, table
from embedrl.embedding import available, make_embedding
from embedrl.embedding.collect import collect_readings
from embedrl.embedding.projection import ExactSearch, line_projection
from embedrl.paths import conf_dir
from embedrl.sim import Arena, Physics, cast_sonar, random_free_poses


def queries(batch: int, seed: int = 12345, sensors: int = 72) -> torch.Tensor:
    """Fresh readings / range of ``sensors`` sonars at random free poses of the collect
    arena."""
    arena = Arena.load("collect")
    poses = random_free_poses(arena, batch, torch.Generator().manual_seed(seed))
    return cast_sonar(arena, poses[:, :2], poses[:, 2], sensors) / 1.5


def bench_embed(batch: int = 1024, dim: int = 2, device: str = "cpu"):
    X = collect_readings(OmegaConf.load(conf_dir() / "collect" / "default.yaml"), Physics())
    fits = []
    fitted = {}
    for name in available():
        emb = make_embedding(name, dim=None if name == "identity" else dim)
        t0 = time.perf_counter()
        emb.fit(X)
        fits.append({"embedding": name, "fit s (3000 x 72)": time.perf_counter() - t0})
        fitted[name] = emb

    q = queries(batch).to(device)
    qn = q.cpu().double().numpy()
    iso = fitted["isomap"]
    t_sk = best_time(lambda: iso.estimator_.transform(qn), repeat=5)
    rows = [{"method": "sklearn Isomap.transform (peer)", "readings/s": batch / t_sk,
             "x sklearn": 1.0}]
    Xd = iso.X_.to(device)

    def cdist_topk():
        return torch.cdist(q, Xd).topk(2, dim=1, largest=False).indices

    t = best_time(cdist_topk, device)
    rows.append({"method": "cdist + topk (neighbours only)", "readings/s": batch / t,
                 "x sklearn": t_sk / t})
    exact = iso.transform(q)
    t_exact = best_time(lambda: iso.transform(q), device, repeat=20)
    rows.append({"method": "line_projection, exact", "readings/s": batch / t_exact,
                 "x sklearn": t_sk / t_exact, "equal to exact": 1.0})
    try:
        approx = make_embedding("isomap", dim=dim, neighbors="approx")
        approx.__dict__.update({k: v for k, v in iso.__dict__.items() if k.endswith("_")})
        y = approx.transform(q)
        t_approx = best_time(lambda: approx.transform(q), device, repeat=20)
        same = (y == exact).all(dim=1).float().mean().item()
        rows.append({"method": "line_projection, approx (faiss HNSW)",
                     "readings/s": batch / t_approx, "x sklearn": t_sk / t_approx,
                     "equal to exact": same})
    except ImportError as exc:
        rows.append({"method": f"approx: {exc}"})
    rows += large_training_set(q, device)
    big = queries(100_000, seed=7).to(device)
    t_big = best_time(lambda: line_projection(big, Xd, iso.Y_.to(device)), device, repeat=1,
                      min_time=0.0)
    rows.append({"method": "line_projection, exact, B = 1e5 (chunked)",
                 "readings/s": big.shape[0] / t_big})
    return fits, rows


def large_training_set(q: torch.Tensor, device: str, n: int = 30_000) -> list[dict]:
    """Exact scan against faiss HNSW where an index is meant to pay: a training set ten times
    the paper's (readings at random free poses; images random, only the search differs)."""
    # as in the collection: no reading where nothing fires, and no exact duplicates (their
    # ties would count as wrong answers when the index picks another copy)
    pool = queries(3 * n, seed=99)
    pool = torch.unique(pool[(pool < 1).any(dim=1)], dim=0)
    gen = torch.Generator().manual_seed(0)
    X = pool[torch.randperm(len(pool), generator=gen)[:n]].to(device)
    n = len(X)
    Y = torch.rand(n, 2, generator=gen).to(device)
    exact_search = ExactSearch(X)
    exact = line_projection(q, X, Y, search=exact_search)
    t_exact = best_time(lambda: line_projection(q, X, Y, search=exact_search), device)
    rows = [{"method": f"line_projection, exact, n_d = {n}", "readings/s": q.shape[0] / t_exact,
             "equal to exact": 1.0}]
    try:
        # lazy: its ImportError is answered below: an optional part
        from embedrl.embedding.ann import FaissIndex
    except ImportError:
        return rows
    try:
        index = FaissIndex(X)
    except ImportError as exc:
        return rows + [{"method": f"approx: {exc}"}]
    y = line_projection(q, X, Y, search=index)
    t = best_time(lambda: line_projection(q, X, Y, search=index), device)
    rows.append({"method": f"line_projection, approx (faiss HNSW), n_d = {n}",
                 "readings/s": q.shape[0] / t,
                 "equal to exact": (y == exact).all(dim=1).float().mean().item()})
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m embedrl.bench embed", description=__doc__)
    ap.add_argument("--batch", type=int, default=1024)
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--device", default="cpu")
    args = ap.parse_args(argv)
    fits, rows = bench_embed(args.batch, args.dim, args.device)
    print(f"embedding bench: n_d = 3000 readings of 72 sensors, dim {args.dim}, "
          f"device {args.device}, torch threads {torch.get_num_threads()}")
    print(table(fits, ["embedding", "fit s (3000 x 72)"]))
    print()
    print(f"translation of B = {args.batch} new readings, 72 sensors to {args.dim} dims:")
    print(table(rows, ["method", "readings/s", "x sklearn", "equal to exact"]))


if __name__ == "__main__":
    main()
