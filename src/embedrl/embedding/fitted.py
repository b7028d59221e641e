"""Fitting an embedding once per (embedding, parameters, readings), shared through the cache."""

from __future__ import annotations

import hashlib

import torch

from embedrl.cache import cached
from embedrl.embedding.base import Embedding

FIT_VERSION = 1


def readings_digest(readings: torch.Tensor) -> str:
    return hashlib.sha256(readings.detach().cpu().contiguous().numpy().tobytes()).hexdigest()


def fit_cached(embedding: Embedding, readings: torch.Tensor) -> Embedding:
    """``embedding.fit(readings)``, or the same fit read back from the cache."""
    cls = type(embedding)
    parts = {"version": FIT_VERSION, "class": f"{cls.__module__}.{cls.__qualname__}",
             "params": embedding.get_params(), "readings": readings_digest(readings),
             "shape": list(readings.shape)}
    return cached("embeddings", parts, lambda: embedding.fit(readings))
