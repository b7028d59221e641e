"""Plugin: linear PCA, the baseline any manifold method should beat."""

import numpy as np
from sklearn.decomposition import PCA as SkPCA

from embedrl.embedding import Embedding


class PCAEmbedding(Embedding):
    def __init__(self, dim=2, whiten=False, **kwargs):
        super().__init__(dim=dim, **kwargs)
        self.whiten = whiten

    def min_readings(self):
        return max(2, self.dim), f"dim = {self.dim}"   # PCA: dim <= min(readings, sensors)

    def _embed(self, X: np.ndarray) -> np.ndarray:
        self.estimator_ = SkPCA(n_components=self.dim, whiten=self.whiten, random_state=0)
        return self.estimator_.fit_transform(X)

    def _native(self, X: np.ndarray) -> np.ndarray:
        return self.estimator_.transform(X)

    def reconstruction_error(self, readings) -> float:
        """Mean squared error of mapping ``readings`` [B, D] to the plane and back
        (``embedrl.embedding.measures``)."""
        X = np.asarray(readings, dtype=np.float64)
        back = self.estimator_.inverse_transform(self.estimator_.transform(X))
        return float(np.mean((back - X) ** 2))
