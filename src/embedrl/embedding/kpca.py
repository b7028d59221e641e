"""Kernel PCA (Schoelkopf et al.), through scikit-learn: the paper's second embedding."""

from __future__ import annotations

import numpy as np
from sklearn.decomposition import KernelPCA as SkKernelPCA

from embedrl.config import UserError
from embedrl.embedding.base import Embedding


class KernelPCA(Embedding):
    """Kernel PCA to ``dim`` dimensions.

    Parameters
    ----------
    kernel : {"rbf", "poly", "sigmoid", "cosine", "linear"}
        The paper does not say; ``rbf`` is **our choice**.
    gamma : float or None
        Kernel coefficient; None means scikit-learn's ``1 / n_features``.
    degree : int
        For ``poly``.
    eigen_solver : {"auto", "dense", "arpack", "randomized"}
    random_state : int
        Seeds the arpack/randomized solvers so fits repeat.
    """

    def __init__(self, dim: int = 2, kernel: str = "rbf", gamma: float | None = None,
                 degree: int = 3, eigen_solver: str = "auto", random_state: int = 0, **kwargs):
        super().__init__(dim=dim, **kwargs)
        self.kernel = kernel
        self.gamma = gamma
        self.degree = degree
        self.eigen_solver = eigen_solver
        self.random_state = random_state

    def _estimator(self) -> SkKernelPCA:
        return SkKernelPCA(n_components=self.dim, kernel=self.kernel, gamma=self.gamma,
                           degree=self.degree, eigen_solver=self.eigen_solver,
                           random_state=self.random_state)

    def _check_params(self, n_features: int) -> None:
        super()._check_params(n_features)
        g = self.gamma           # scikit-learn allows 0: a constant kernel, no embedding
        if g is not None and not (isinstance(g, int | float) and not isinstance(g, bool)
                                  and 0 < g < np.inf):
            raise UserError(f"gamma = {g!r}: expected null (1 / sensors) or a finite number "
                             "> 0")

    def _embed(self, X: np.ndarray) -> np.ndarray:
        self.estimator_ = self._estimator()
        return self.estimator_.fit_transform(X)

    def _native(self, X: np.ndarray) -> np.ndarray:
        return self.estimator_.transform(X)
