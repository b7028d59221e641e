"""Measures of a fit, computed once and kept in the cache beside it.

- ``trustworthiness``: scikit-learn's (Venna and Kaski): are the images' nearest
  neighbours neighbours among the readings too?  1 is perfect.
- ``continuity``: the same with the roles swapped: are the readings' neighbours kept
  near among the images?
- ``reconstruction_mse``: where the embedding maps back to readings (the autoencoder's
  decoder, PCA's inverse): the mean squared error, in (readings / range)^2.
- ``fit_seconds``: the fit's wall time, as it was when the fit was made (not repeatable).
- ``native_gap_mean`` / ``native_gap_p95``: where the embedding has an out-of-sample map
  of its own, how far its images of held-out readings lie from the paper's translation
  of the same readings (Euclidean distance in the scaled images' units; the images span
  [0, 1] on each axis).

The held-out readings are a second collection in the same arena (``collect.seed + 1``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping

import numpy as np
import torch
from sklearn.manifold import trustworthiness

from embedrl.cache import cached
from embedrl.embedding.base import Embedding
from embedrl.embedding.fitted import key_parts, readings_digest
from embedrl.sim.physics import Physics

MEASURES_VERSION = 1
N_NEIGHBORS = 10          # of trustworthiness and continuity
COLUMNS = ["trustworthiness", "continuity", "reconstruction_mse", "fit_seconds",
           "native_gap_mean", "native_gap_p95"]


def has_native(embedding: Embedding) -> bool:
    return type(embedding)._native is not Embedding._native


def measure_fit(embedding: Embedding, readings: torch.Tensor,
                held_out: torch.Tensor | None = None, n_neighbors: int = N_NEIGHBORS) -> dict:
    """The measures above of ``embedding`` fitted on ``readings`` [n, D]; ``held_out``
    [m, D] readings it was not fitted on (for the native map's gap)."""
    X = readings.detach().cpu().double().numpy()
    Y = embedding.Y_.detach().cpu().double().numpy()
    k = min(n_neighbors, X.shape[0] // 2 - 1)
    out = {"trustworthiness": float(trustworthiness(X, Y, n_neighbors=k)),
           "continuity": float(trustworthiness(Y, X, n_neighbors=k)),
           "reconstruction_mse": math.nan, "fit_seconds":
           float(getattr(embedding, "fit_seconds_", math.nan)),
           "native_gap_mean": math.nan, "native_gap_p95": math.nan}
    if hasattr(embedding, "reconstruction_error"):
        out["reconstruction_mse"] = float(embedding.reconstruction_error(readings))
    if held_out is not None and has_native(embedding):
        line, native = (_with_projection(embedding, p) for p in ("line", "native"))
        gap = torch.linalg.vector_norm(native.transform(held_out).double()
                                       - line.transform(held_out).double(), dim=1).numpy()
        out["native_gap_mean"] = float(gap.mean())
        out["native_gap_p95"] = float(np.quantile(gap, 0.95))
    return out


def measures_for(embedding: Embedding, readings: torch.Tensor, *, collect: Mapping,
                 physics: Physics, sensors: int) -> dict:
    """The measures of a fitted ``embedding`` (trained on ``readings``), cached; the held-out
    readings are a second collection of the ``collect`` group (its seed + 1) seen by
    ``sensors`` sonars (a run spec's parts: ``RunSpec.fitted_embedding`` gives the first
    two)."""
    # lazy: the collection loads numba; this module does not
    from embedrl.embedding.collect import collect_readings, readings_for
    held = {key: collect[key] for key in collect}
    held["seed"] = int(held["seed"]) + 1
    held_out = readings_for(collect_readings(held, physics), int(sensors))
    parts = {"version": MEASURES_VERSION, "n_neighbors": N_NEIGHBORS,
             "fit": key_parts(embedding, readings_digest(readings), list(readings.shape)),
             "held_out": readings_digest(held_out)}
    return cached("measures", parts, lambda: measure_fit(embedding, readings, held_out))


def _with_projection(embedding: Embedding, projection: str) -> Embedding:
    view = copy.copy(embedding)           # the fitted attributes shared, not copied
    view.__dict__.pop("_on_device", None)
    view.projection = projection
    return view
