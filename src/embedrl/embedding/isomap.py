"""Isomap (Tenenbaum et al.), through scikit-learn: the paper's main embedding."""

from __future__ import annotations

import numpy as np
from sklearn.manifold import Isomap as SkIsomap

from embedrl.embedding.base import Embedding


class Isomap(Embedding):
    """Isomap to ``dim`` dimensions.

    Parameters
    ----------
    n_neighbors : int
        Neighbours of the k-NN graph whose shortest paths give the geodesic distances.
    eigen_solver : {"auto", "arpack", "dense"}
    path_method : {"auto", "FW", "D"}
    """

    def __init__(self, dim: int = 2, n_neighbors: int = 10, eigen_solver: str = "auto",
                 path_method: str = "auto", **kwargs):
        super().__init__(dim=dim, **kwargs)
        self.n_neighbors = n_neighbors
        self.eigen_solver = eigen_solver
        self.path_method = path_method

    def _estimator(self) -> SkIsomap:
        return SkIsomap(n_neighbors=self.n_neighbors, n_components=self.dim,
                        eigen_solver=self.eigen_solver, path_method=self.path_method)

    def _embed(self, X: np.ndarray) -> np.ndarray:
        self.estimator_ = self._estimator()
        return self.estimator_.fit_transform(X)

    def _native(self, X: np.ndarray) -> np.ndarray:
        return self.estimator_.transform(X)
