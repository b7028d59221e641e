"""Landmark Isomap (de Silva & Tenenbaum, 2003/2004): Isomap's images from the geodesic
distances to a few landmarks, so a fit of n readings holds [landmarks, n] distances instead
of scikit-learn's dense [n, n] (30,000 readings: 0.24 GB at 1,000 landmarks against 7.2 GB,
and as much again for its kernel).

Written here because no well-kept library offers it (scikit-learn's Isomap computes every
pair; megaman, which had it, is unmaintained).  What a library does do is used: the k-NN
graph (``sklearn.neighbors.kneighbors_graph``), joining its components as scikit-learn's
Isomap does, and the geodesics (``scipy.sparse.csgraph.dijkstra`` from the landmarks only).

Landmark MDS: classical MDS of the landmarks' own squared geodesics ``D2 [L, L]`` gives
their coordinates ``sqrt(lambda_k) v_k``; every reading is then placed by distance-based
triangulation, ``y_i = -1/2 * v_k / sqrt(lambda_k) . (d2_i - mean_j D2[:, j])``, with
``d2_i`` its squared geodesics to the landmarks.  With every reading a landmark this is
classical MDS of all geodesics, i.e. scikit-learn's Isomap (tests/test_landmark.py holds
it to that, up to each dimension's sign).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.sparse import SparseEfficiencyWarning
from scipy.sparse.csgraph import connected_components, dijkstra
from sklearn.neighbors import kneighbors_graph
from sklearn.utils.graph import _fix_connected_components  # what Isomap calls

from embedrl.config import UserError


def neighbour_graph(X: np.ndarray, n_neighbors: int):
    """The k-NN distance graph of the readings [n, D], its components joined by their
    nearest pairs (as scikit-learn's Isomap does, with its warning)."""
    graph = kneighbors_graph(X, n_neighbors, mode="distance")
    n_components, labels = connected_components(graph, directed=False)
    if n_components > 1:
        warnings.warn(f"the k-NN graph of {X.shape[0]} readings has {n_components} "
                      "components; joining them by their nearest pairs, as Isomap does",
                      stacklevel=3)
        with warnings.catch_warnings():     # it sets entries of a CSR graph: slow, not wrong
            warnings.simplefilter("ignore", SparseEfficiencyWarning)
            graph = _fix_connected_components(X=X, graph=graph,
                                              n_connected_components=n_components,
                                              component_labels=labels, mode="distance")
    return graph


def choose_landmarks(n: int, landmarks: int, seed: int) -> np.ndarray:
    """``landmarks`` distinct readings drawn at random (seeded), in increasing order; all
    of them where there are no more readings than that."""
    if landmarks >= n:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, size=landmarks, replace=False))


def landmark_isomap(X: np.ndarray, dim: int, n_neighbors: int = 10, landmarks: int = 1000,
                    seed: int = 0) -> np.ndarray:
    """Raw Isomap images [n, dim] of the readings X [n, D] from their geodesics to
    ``landmarks`` of them (float64)."""
    if landmarks <= dim:
        raise UserError(f"landmarks = {landmarks}: expected more than dim = {dim}")
    graph = neighbour_graph(X, n_neighbors)
    chosen = choose_landmarks(X.shape[0], landmarks, seed)
    d2 = dijkstra(graph, directed=False, indices=chosen) ** 2         # [L, n]
    inner = d2[:, chosen]                                              # [L, L]
    L = len(chosen)
    centred = np.eye(L) - 1.0 / L
    values, vectors = np.linalg.eigh(-0.5 * centred @ inner @ centred)
    top = np.argsort(values)[::-1][:dim]
    values, vectors = values[top], vectors[:, top]
    if not (values > 0).all():
        raise UserError(f"landmark Isomap: {int((values <= 0).sum())} of the top {dim} "
                        f"eigenvalues of {L} landmarks are not positive; raise "
                        "embedding.landmarks")
    pseudo = vectors / np.sqrt(values)                                 # [L, dim]
    return -0.5 * (d2 - inner.mean(axis=1, keepdims=True)).T @ pseudo
