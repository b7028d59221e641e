"""Plugin: Locally Linear Embedding (Roweis and Saul), through scikit-learn."""

import numpy as np
from sklearn.manifold import LocallyLinearEmbedding

from embedrl.embedding import Embedding


class LLEEmbedding(Embedding):
    def __init__(self, dim=2, n_neighbors=12, method="standard", reg=1e-3, **kwargs):
        super().__init__(dim=dim, **kwargs)
        self.n_neighbors = n_neighbors
        self.method = method
        self.reg = reg

    def min_readings(self):
        # each reading is rebuilt from n_neighbors others; the eigenvectors need dim + 1
        need = max(self.n_neighbors + 1, self.dim + 1)
        return need, f"n_neighbors = {self.n_neighbors}, dim = {self.dim}"

    def _embed(self, X: np.ndarray) -> np.ndarray:
        # dense: arpack's iterations vary with the platform's BLAS; dense repeats exactly
        self.estimator_ = LocallyLinearEmbedding(
            n_neighbors=self.n_neighbors, n_components=self.dim, method=self.method,
            reg=self.reg, eigen_solver="dense", random_state=0)
        return self.estimator_.fit_transform(X)

    def _native(self, X: np.ndarray) -> np.ndarray:
        return self.estimator_.transform(X)
