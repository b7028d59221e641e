"""The ``Embedding`` interface: fit on training readings, translate new ones.

Subclasses implement ``_embed`` (training readings -> raw images, numpy) and, where the
backend has one, ``_native`` (its own out-of-sample map).  Everything else (scaling to
[0, 1], the paper's translation, devices, approximate neighbours) lives here, so a new
embedding is a dozen lines.  Conventions follow scikit-learn: constructor arguments are
stored untouched (no work in ``__init__``), ``fit`` returns ``self``, fitted attributes end
in ``_``.
"""

from __future__ import annotations

import inspect
import time
from abc import ABC, abstractmethod

import numpy as np

from embedrl import lazy
from embedrl.config import UserError
from embedrl.embedding.ann import FaissIndex
from embedrl.embedding.legacy import upgrade_pickled
from embedrl.embedding.projection import ExactSearch, line_projection

# lazy: torch on first use; the command line builds this class to check its parameters
torch = lazy.module("torch")

PROJECTIONS = ("line", "native")
NEIGHBORS = ("exact", "approx")


class Embedding(ABC):
    """Maps readings [B, D] in [0, 1] to images [B, dim] in about [0, 1].

    Parameters
    ----------
    dim : int
        Dimension of the images.
    projection : {"line", "native"}
        Out-of-sample map: the paper's ``line_projection`` (default), or the backend's
        own transform where it has one (for comparison).
    neighbors : {"exact", "approx"}
        Neighbour search of ``line_projection``: exhaustive, or an approximate index.
    clip_alpha : bool
        Clip the translation's ``alpha`` to [0, 1] (the paper does not).

    Attributes (after ``fit``)
    --------------------------
    X_ : Tensor float32 [n, D]
        The training readings.
    Y_ : Tensor float32 [n, dim]
        Their images, scaled to [0, 1] per dimension.
    y_min_, y_range_ : ndarray [dim]
        The scaling: ``Y_ = (raw - y_min_) / y_range_``.
    n_features_in_ : int
    fit_seconds_ : float
        Wall time of ``_embed`` (the backend's fit), in seconds.
    """

    def __init__(self, dim: int = 2, projection: str = "line", neighbors: str = "exact",
                 clip_alpha: bool = False):
        self.dim = dim
        self.projection = projection
        self.neighbors = neighbors
        self.clip_alpha = clip_alpha

    # -- what a subclass writes ------------------------------------------------------------
    @abstractmethod
    def _embed(self, X: np.ndarray) -> np.ndarray:
        """Raw images [n, dim] of the training readings X [n, D] (float64)."""

    def _estimator(self):
        """The backend's estimator with this embedding's parameters, unfitted (None where
        there is none): ``_check_params`` has scikit-learn validate it before any work."""
        return None

    def _native(self, X: np.ndarray) -> np.ndarray:
        """The backend's own out-of-sample map, raw images [B, dim]; optional."""
        raise NotImplementedError(f"{type(self).__name__} has no out-of-sample map of its own; "
                                  "use projection='line'")

    # -- the interface ---------------------------------------------------------------------
    def get_params(self) -> dict:
        """Constructor arguments, as scikit-learn's ``get_params`` (used in cache keys)."""
        names = []
        for cls in type(self).__mro__:
            if cls is object:
                continue
            for p in inspect.signature(cls.__init__).parameters.values():
                if p.name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD) \
                        and p.name not in names:
                    names.append(p.name)
        return {n: getattr(self, n) for n in names if hasattr(self, n)}

    def key_params(self) -> dict:
        """The parameters a fit's cache entry is keyed by: ``get_params()``, less what a
        subclass added at the value its earlier fits had (they keep their entries)."""
        return self.get_params()

    def _check_params(self, n_features: int) -> None:
        if not isinstance(self.dim, int | np.integer) or not 1 <= self.dim <= n_features:
            raise UserError(f"dim = {self.dim} must be an int from 1 to the number of "
                             f"sensors ({n_features})")
        if self.projection not in PROJECTIONS:
            raise UserError(f"projection = {self.projection!r}: expected one of {PROJECTIONS}")
        if self.neighbors not in NEIGHBORS:
            raise UserError(f"neighbors = {self.neighbors!r}: expected one of {NEIGHBORS}")
        if not isinstance(self.clip_alpha, bool | np.bool_):
            raise UserError(f"clip_alpha = {self.clip_alpha!r}: expected true or false")
        estimator = self._estimator()
        if estimator is not None and hasattr(estimator, "_validate_params"):
            try:                            # scikit-learn's own constraints, one line each
                estimator._validate_params()
            except ValueError as exc:
                raise UserError(str(exc).strip().splitlines()[0]) from None

    def min_readings(self) -> tuple[int, str]:
        """The fewest training readings a fit of these parameters takes, and the parameter
        that asks for them (``"n_neighbors = 10"``).  ``fit`` refuses fewer, and so does the
        check of a config before any work (``collect.n_d``), each in one line; without it
        the backend's own error came from deep in a fit.  Default: ``dim + 1`` (and 2, the
        translation's nearest two); a subclass adds what its backend needs."""
        return max(2, self.dim + 1), f"dim = {self.dim}"

    def check_readings(self, n: int, what: str = "training readings") -> None:
        """A ``UserError`` naming ``what`` (``collect.n_d``) where ``n`` readings are fewer
        than ``min_readings`` asks for."""
        need, why = self.min_readings()
        if n < need:
            raise UserError(f"{what} = {n}: {type(self).__name__} with {why} needs at least "
                            f"{need} training readings")

    def fit(self, readings) -> Embedding:
        """Fit on training readings [n, D] scaled to [0, 1]; returns ``self``."""
        X = _as_numpy(readings)
        if X.ndim != 2 or X.shape[0] < 2:
            raise ValueError(f"fit expects readings [n, D] with n >= 2, got {list(X.shape)}")
        if not np.isfinite(X).all():
            row = int(np.flatnonzero(~np.isfinite(X).all(axis=1))[0])
            raise ValueError(f"fit expects finite readings; row {row} is {X[row].tolist()[:6]}"
                             "... (readings are distances / range, in [0, 1])")
        self._check_params(X.shape[1])
        self.check_readings(X.shape[0])
        started = time.perf_counter()
        raw = np.asarray(self._embed(X), dtype=np.float64)
        self.fit_seconds_ = time.perf_counter() - started
        if raw.shape != (X.shape[0], self.dim):
            raise ValueError(f"{type(self).__name__}._embed returned {list(raw.shape)}, "
                             f"expected {[X.shape[0], self.dim]}")
        self.y_min_ = raw.min(axis=0)
        spread = raw.max(axis=0) - self.y_min_
        self.y_range_ = np.where(spread > 0, spread, 1.0)
        self.X_ = torch.from_numpy(X).float()
        self.Y_ = torch.from_numpy((raw - self.y_min_) / self.y_range_).float()
        self.n_features_in_ = X.shape[1]
        self._on_device = {}
        return self

    def transform(self, readings: torch.Tensor) -> torch.Tensor:
        """Images [B, dim] of readings [B, D], on the readings' device, in about [0, 1]
        (out-of-sample points may overshoot a little)."""
        x = self._checked(readings)
        if self.projection == "native":
            return self._native_images(x)
        X, Y, search = self._fitted_on(x.device)
        return line_projection(x.float(), X, Y, clip=self.clip_alpha, search=search)

    def _native_images(self, x: torch.Tensor) -> torch.Tensor:
        """``projection=native``: the backend's map, scaled as the training images, float32
        on ``x``'s device.  Through numpy on CPU; a torch backend overrides this to stay on
        the device (the autoencoder's encoder)."""
        raw = self._native(x.detach().cpu().double().numpy())
        y = (np.asarray(raw) - self.y_min_) / self.y_range_
        return torch.from_numpy(y).to(device=x.device, dtype=torch.float32)

    def _checked(self, readings) -> torch.Tensor:
        """``readings`` as a tensor, after the checks every ``transform`` makes: fitted,
        [B, n_features_in_], finite."""
        if not hasattr(self, "X_"):
            raise RuntimeError(f"{type(self).__name__} is not fitted: call fit(readings) first")
        x = torch.as_tensor(readings)
        if x.ndim != 2 or x.shape[1] != self.n_features_in_:
            raise ValueError(f"transform expects readings [B, {self.n_features_in_}], "
                             f"got {list(x.shape)}")
        if not bool(torch.isfinite(x).all()):
            raise ValueError("transform expects finite readings (distances / range, in "
                             f"[0, 1]); got {int((~torch.isfinite(x)).any(dim=1).sum())} "
                             "rows with NaN or inf")
        return x

    def fit_transform(self, readings) -> torch.Tensor:
        """``fit(readings)``, then the training images ``Y_`` [n, dim] (scikit-learn's
        convention)."""
        return self.fit(readings).Y_

    def _fitted_on(self, device: torch.device):
        """X_, Y_ (and the approximate index) on ``device``, moved once and kept."""
        cache = self.__dict__.setdefault("_on_device", {})
        key = str(device)
        if key not in cache:
            X = self.X_.to(device)
            if self.neighbors == "approx":
                search = FaissIndex(self.X_)
            else:
                search = ExactSearch(X)
            cache[key] = (X, self.Y_.to(device), search)
        return cache[key]

    def __getstate__(self):
        # device copies and faiss indexes are rebuilt on demand, not pickled
        state = self.__dict__.copy()
        state.pop("_on_device", None)
        return state

    def __setstate__(self, state):
        # a fit an earlier version pickled gains the attributes added since (legacy.py)
        self.__dict__.update(upgrade_pickled(type(self), state))

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"


def without_exact_fit(params: dict) -> dict:
    """Cache-key parameters of an embedding with an approximate ``method``: at
    ``method=exact`` neither it nor ``landmarks`` (which then does nothing) are in the key,
    as before they existed."""
    if params.get("method") != "exact":
        return params
    return {k: v for k, v in params.items() if k not in ("method", "landmarks")}


def _as_numpy(readings) -> np.ndarray:
    if isinstance(readings, torch.Tensor):
        readings = readings.detach().cpu().double().numpy()
    return np.asarray(readings, dtype=np.float64)


def is_integer(value) -> bool:
    """An int (numpy's too), not a bool: what an embedding's count parameters accept."""
    return isinstance(value, int | np.integer) and not isinstance(value, bool)
