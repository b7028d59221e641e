"""Plugin: Laplacian Eigenmaps (Belkin and Niyogi), scikit-learn's SpectralEmbedding.

SpectralEmbedding has no out-of-sample map of its own: the paper's line projection
(the base class's default) translates new readings."""

import numpy as np
from sklearn.manifold import SpectralEmbedding

from embedrl.embedding import Embedding


class LaplacianEigenmaps(Embedding):
    def __init__(self, dim=2, n_neighbors=12, **kwargs):
        super().__init__(dim=dim, **kwargs)
        self.n_neighbors = n_neighbors

    def min_readings(self):
        # the graph takes n_neighbors readings (itself among them); the Laplacian's first
        # eigenvector is dropped, so dim + 2
        need = max(self.n_neighbors, self.dim + 2)
        return need, f"n_neighbors = {self.n_neighbors}, dim = {self.dim}"

    def _embed(self, X: np.ndarray) -> np.ndarray:
        self.estimator_ = SpectralEmbedding(n_components=self.dim, affinity="nearest_neighbors",
                                            n_neighbors=self.n_neighbors, random_state=0)
        return self.estimator_.fit_transform(X)
