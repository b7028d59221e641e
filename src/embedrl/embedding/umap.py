"""UMAP (McInnes, Healy and Melville), through umap-learn: an optional extra."""

from __future__ import annotations

import functools
import inspect
import math
import warnings

import numpy as np
import torch

from embedrl.config import UserError
from embedrl.embedding.base import Embedding, is_integer


class UMAP(Embedding):
    """UMAP to ``dim`` dimensions (``pip install "embedrl[umap]"``).

    Parameters
    ----------
    n_neighbors : int
        Size of the local neighbourhood of the fuzzy graph (>= 2).
    min_dist : float
        How tightly the layout packs neighbours (>= 0).
    metric : str
        umap-learn's name of the distance between readings.
    n_epochs : int or None
        Layout epochs; None is umap-learn's choice.
    random_state : int
        Seeds the layout: with it umap-learn computes on one thread, and the fit repeats.
    """

    def __init__(self, dim: int = 2, n_neighbors: int = 15, min_dist: float = 0.1,
                 metric: str = "euclidean", n_epochs: int | None = None, random_state: int = 0,
                 **kwargs):
        super().__init__(dim=dim, **kwargs)
        self.n_neighbors = n_neighbors
        self.min_dist = min_dist
        self.metric = metric
        self.n_epochs = n_epochs
        self.random_state = random_state

    def _check_params(self, n_features: int) -> None:
        super()._check_params(n_features)
        # umap-learn declares no scikit-learn constraints; the ones it checks late, here
        if not is_integer(self.n_neighbors) or self.n_neighbors < 2:
            raise UserError(f"n_neighbors = {self.n_neighbors!r}: expected an integer >= 2")
        if not (isinstance(self.min_dist, int | float) and not isinstance(self.min_dist, bool)
                and math.isfinite(self.min_dist) and self.min_dist >= 0):
            raise UserError(f"min_dist = {self.min_dist!r}: expected a finite number >= 0")
        if self.n_epochs is not None and (not is_integer(self.n_epochs) or self.n_epochs < 1):
            raise UserError(f"n_epochs = {self.n_epochs!r}: expected null or an integer >= 1")
        if not is_integer(self.random_state):
            raise UserError(f"random_state = {self.random_state!r}: expected an integer "
                             "(a fit without a seed would not repeat)")
        names = sorted(_umap().distances.named_distances)
        if self.metric not in names:
            raise UserError(f"metric = {self.metric!r}: expected one of umap-learn's "
                             f"{', '.join(names[:8])}, ...")

    def min_readings(self) -> tuple[int, str]:
        # umap-learn takes n_neighbors down to the readings there are, but not below 3
        return 3, "its neighbour graph"

    def _estimator(self):
        return None        # no scikit-learn constraints to validate (see _check_params)

    def _embed(self, X: np.ndarray) -> np.ndarray:

        with warnings.catch_warnings():      # "n_jobs overridden to 1 by random_state": meant
            warnings.filterwarnings("ignore", message=".*n_jobs value.*")
            umap = _umap()
            self.estimator_ = umap.UMAP(
                n_components=self.dim, n_neighbors=self.n_neighbors, min_dist=self.min_dist,
                metric=self.metric, n_epochs=self.n_epochs, random_state=self.random_state,
                n_jobs=1, **_legacy_layout(umap.UMAP))
            return self.estimator_.fit_transform(X)

    def _native(self, X: np.ndarray) -> np.ndarray:
        return self.estimator_.transform(X)


def _umap():
    try:
        # lazy: umap comes with the umap extra; without it, a line says what to install
        import umap
        import umap.distances
    except ImportError:
        raise UserError('embedding=umap needs umap-learn: pip install "embedrl[umap]"') \
            from None
    _cache_kernels(umap)
    return umap


@functools.cache                 # once a process: _umap() is called by every check and fit
def _cache_kernels(umap) -> None:
    """umap-learn's kernels that it compiles without ``cache=True`` (the fit of a few
    thousand readings: its exact neighbours, ``smooth_knn_dist``, the membership strengths)
    cached like the rest, beside the installed package: each process that fitted UMAP spent
    some 10 to 15 s of CPU compiling them again (``warm_up`` fills the cache with the
    install).  ``enable_caching`` is how numba's ``cache=True`` sets up a dispatcher; one
    compiled already keeps what it has and caches what it compiles next."""
    # lazy: numba comes with umap-learn; the modules' own imports load it
    from numba.core.caching import NullCache
    from numba.core.registry import CPUDispatcher
    for module in (umap.umap_, umap.layouts, umap.utils, umap.spectral):
        for kernel in vars(module).values():
            if isinstance(kernel, CPUDispatcher) and isinstance(kernel._cache, NullCache):
                kernel.enable_caching()


def _legacy_layout(estimator) -> dict:
    """umap-learn 0.6 warns that a later release will change its default layout (and so
    every embedding); the 0.5 pipeline, which results/embeddings used, is asked for by name
    where the option exists (0.5 has only that pipeline)."""
    return ({"compatibility_layout": True}
            if "compatibility_layout" in inspect.signature(estimator).parameters else {})


def warm_up() -> None:
    """Compile umap-learn's and pynndescent's numba kernels once for this environment:
    a small fit and transform of the types a run uses, and a fit of a few readings.  They
    are cached beside the installed packages (``cache=True``, and ``_cache_kernels`` for
    those umap-learn compiles without it), so the first ``embedding=umap`` run (or test)
    of a new environment does not spend two minutes of one core compiling them;
    ``make setup`` calls it.  Nothing happens without the ``umap`` extra."""
    try:
        _umap()
    except ValueError:
        return
    readings = torch.rand(600, 24, generator=torch.Generator().manual_seed(0)) * 1.5
    UMAP(dim=2, n_epochs=30, projection="native").fit(readings).transform(readings[:50])
    with warnings.catch_warnings():      # fewer readings than neighbours: umap truncates
        warnings.simplefilter("ignore", UserWarning)
        UMAP(dim=2).fit(readings[:8])   # umap-learn's own epochs: the types of a run's fit
