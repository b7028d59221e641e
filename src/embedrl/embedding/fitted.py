"""Fitting an embedding once per (embedding, parameters, readings), shared through the cache."""

from __future__ import annotations

import hashlib

import torch

from embedrl.cache import cached
from embedrl.embedding.base import Embedding

FIT_VERSION = 2  # 2: fits keep fit_seconds_ (embedding/measures.py)


def readings_digest(readings: torch.Tensor) -> str:
    return hashlib.sha256(readings.detach().cpu().contiguous().numpy().tobytes()).hexdigest()


def key_parts(embedding: Embedding, digest: str, shape: list) -> dict:
    """What a fit's cache entry is keyed by: the class, its parameters, the readings."""
    cls = type(embedding)
    return {"version": FIT_VERSION, "class": f"{cls.__module__}.{cls.__qualname__}",
            "params": embedding.key_params(), "readings": digest, "shape": list(shape)}


def fit_cached(embedding: Embedding, readings: torch.Tensor) -> Embedding:
    """``embedding.fit(readings)``, or the same fit read back from the cache."""
    parts = key_parts(embedding, readings_digest(readings), list(readings.shape))
    return cached("embeddings", parts, lambda: embedding.fit(readings))
