"""Small timing helpers shared by the benchmarks."""

from __future__ import annotations

import time
from collections.abc import Callable

import torch

from embedrl.report.tables import markdown


def sync(device) -> None:
    if torch.device(device).type == "cuda":
        torch.cuda.synchronize()


def best_time(fn: Callable[[], object], device="cpu", repeat: int = 5,
              min_time: float = 0.2) -> float:
    """Seconds per call: the best of ``repeat`` rounds, each of calls lasting ``min_time``."""
    fn()
    sync(device)
    t0 = time.perf_counter()
    fn()
    sync(device)
    one = max(time.perf_counter() - t0, 1e-6)
    calls = max(1, int(min_time / one))
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        sync(device)
        best = min(best, (time.perf_counter() - t0) / calls)
    return best


def table(rows: list[dict], columns: list[str]) -> str:
    """A Markdown table of ``rows`` (dicts), columns in the given order."""
    def fmt(v):
        if isinstance(v, float):
            return f"{v:.3g}" if abs(v) < 1e3 else f"{v:.3e}"
        return str(v)
    return markdown(columns, [[fmt(r.get(c, "")) for c in columns] for r in rows]).rstrip("\n")
