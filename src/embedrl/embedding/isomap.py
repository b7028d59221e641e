"""Isomap (Tenenbaum et al.), through scikit-learn: the paper's main embedding; landmark
Isomap (embedding/landmark.py) for more readings than a dense geodesic matrix fits."""

from __future__ import annotations

import contextlib

import numpy as np
from sklearn.manifold import Isomap as SkIsomap

from embedrl.config import UserError, check_integer
from embedrl.embedding.base import Embedding, without_exact_fit
from embedrl.embedding.landmark import landmark_isomap

METHODS = ("exact", "landmark")


@contextlib.contextmanager
def _global_seed(seed: int):
    """numpy's global generator seeded for the block, and as it was after it.  scikit-learn's
    Isomap takes no ``random_state``, and its eigensolver (ARPACK, for 3,000 readings) starts
    from a vector drawn from the global generator: each process's fit then differed in its
    last bits (the float32 images mostly did not).  Seeded, a fit is the same bytes in every
    process, and, pinned, on every machine."""
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


class Isomap(Embedding):
    """Isomap to ``dim`` dimensions.

    Parameters
    ----------
    n_neighbors : int
        Neighbours of the k-NN graph whose shortest paths give the geodesic distances.
    eigen_solver : {"auto", "arpack", "dense"}
    path_method : {"auto", "FW", "D"}
    method : {"exact", "landmark"}
        ``exact``: scikit-learn's Isomap, every pair's geodesic ([n, n] float64: 7.2 GB at
        30,000 readings).  ``landmark``: landmark Isomap, the geodesics to ``landmarks``
        readings drawn at random (seed 0) only; approximate, the same where every reading
        is a landmark.  Its images have no native out-of-sample map (``projection=line``).
    landmarks : int
        Landmarks of ``method=landmark`` (all readings where there are fewer).
    """

    def __init__(self, dim: int = 2, n_neighbors: int = 10, eigen_solver: str = "auto",
                 path_method: str = "auto", method: str = "exact", landmarks: int = 1000,
                 **kwargs):
        super().__init__(dim=dim, **kwargs)
        self.n_neighbors = n_neighbors
        self.eigen_solver = eigen_solver
        self.path_method = path_method
        self.method = method
        self.landmarks = landmarks

    def key_params(self) -> dict:
        return without_exact_fit(self.get_params())

    def _estimator(self) -> SkIsomap:
        return SkIsomap(n_neighbors=self.n_neighbors, n_components=self.dim,
                        eigen_solver=self.eigen_solver, path_method=self.path_method)

    def _check_params(self, n_features: int) -> None:
        super()._check_params(n_features)
        if self.method not in METHODS:
            raise UserError(f"method = {self.method!r}: expected one of {', '.join(METHODS)}")
        check_integer("landmarks", self.landmarks, low=self.dim + 1)
        if self.method == "landmark" and self.projection == "native":
            raise UserError("projection = native: landmark Isomap has no out-of-sample map "
                             "of its own; use projection=line or method=exact")

    def min_readings(self) -> tuple[int, str]:
        # scikit-learn's neighbour graph takes each reading's n_neighbors others
        return max(super().min_readings(),
                   (self.n_neighbors + 1, f"n_neighbors = {self.n_neighbors}"))

    def _embed(self, X: np.ndarray) -> np.ndarray:
        if self.method == "landmark":
            return landmark_isomap(X, self.dim, self.n_neighbors, self.landmarks)
        self.estimator_ = self._estimator()
        with _global_seed(0):
            return self.estimator_.fit_transform(X)

    def _native(self, X: np.ndarray) -> np.ndarray:
        return self.estimator_.transform(X)
