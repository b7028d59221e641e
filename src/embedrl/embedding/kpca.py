"""Kernel PCA (Schoelkopf et al.), through scikit-learn: the paper's second embedding; for
more readings than a dense kernel fits, PCA of scikit-learn's Nystroem features."""

from __future__ import annotations

import numpy as np
from sklearn.decomposition import PCA
from sklearn.decomposition import KernelPCA as SkKernelPCA
from sklearn.kernel_approximation import Nystroem
from sklearn.pipeline import make_pipeline

from embedrl.config import UserError, check_integer
from embedrl.embedding.base import Embedding, without_exact_fit

METHODS = ("exact", "nystroem")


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
        Seeds the arpack/randomized solvers (and Nystroem's sample) so fits repeat.
    method : {"exact", "nystroem"}
        ``exact``: scikit-learn's KernelPCA on the dense [n, n] kernel (7.2 GB at 30,000
        readings).  ``nystroem``: PCA of ``sklearn.kernel_approximation.Nystroem``'s
        features from ``landmarks`` readings drawn at random; approximate, the same where
        every reading is one (the features then span the kernel exactly).
    landmarks : int
        Nystroem's ``n_components`` (all readings where there are fewer).
    """

    def __init__(self, dim: int = 2, kernel: str = "rbf", gamma: float | None = None,
                 degree: int = 3, eigen_solver: str = "auto", random_state: int = 0,
                 method: str = "exact", landmarks: int = 1000, **kwargs):
        super().__init__(dim=dim, **kwargs)
        self.kernel = kernel
        self.gamma = gamma
        self.degree = degree
        self.eigen_solver = eigen_solver
        self.random_state = random_state
        self.method = method
        self.landmarks = landmarks

    def key_params(self) -> dict:
        return without_exact_fit(self.get_params())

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
        if self.method not in METHODS:
            raise UserError(f"method = {self.method!r}: expected one of {', '.join(METHODS)}")
        check_integer("landmarks", self.landmarks, low=self.dim)

    def min_readings(self) -> tuple[int, str]:
        # the kernel matrix of n readings (or Nystroem's n landmarks) has dim components
        return max(2, self.dim), f"dim = {self.dim}"

    def _embed(self, X: np.ndarray) -> np.ndarray:
        if self.method == "nystroem":
            features = Nystroem(kernel=self.kernel, gamma=self.gamma, degree=self.degree,
                                n_components=min(self.landmarks, X.shape[0]),
                                random_state=self.random_state)
            self.estimator_ = make_pipeline(features, PCA(self.dim, svd_solver="full"))
        else:
            self.estimator_ = self._estimator()
        return self.estimator_.fit_transform(X)

    def _native(self, X: np.ndarray) -> np.ndarray:
        return self.estimator_.transform(X)
