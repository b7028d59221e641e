"""IBP.j of the paper: no reduction, the scaled readings themselves (dim = sensors)."""

from __future__ import annotations

import numpy as np

from embedrl import lazy
from embedrl.config import UserError
from embedrl.embedding.base import Embedding

# lazy: torch on first use; the command line builds this class to check its parameters
torch = lazy.module("torch")


class Identity(Embedding):
    """No reduction: ``transform`` returns the readings unchanged.

    ``dim`` may be left as None (it becomes the number of sensors); otherwise it must
    equal it."""

    def __init__(self, dim: int | None = None, **kwargs):
        super().__init__(dim=dim, **kwargs)

    def _check_params(self, n_features: int) -> None:
        if self.dim is None:
            self.dim = n_features
        if self.dim != n_features:
            raise UserError(f"identity keeps every sensor: dim = {self.dim} must equal "
                             f"sensors = {n_features}")
        super()._check_params(n_features)

    def min_readings(self) -> tuple[int, str]:
        return 2, "the translation's nearest two"

    def _embed(self, X: np.ndarray) -> np.ndarray:
        return X

    def fit(self, readings) -> Identity:
        super().fit(readings)
        self.y_min_ = np.zeros(self.dim)   # no rescaling: readings / range already in [0, 1]
        self.y_range_ = np.ones(self.dim)
        self.Y_ = self.X_.clone()
        return self

    def _native(self, X: np.ndarray) -> np.ndarray:
        return X

    def transform(self, readings: torch.Tensor) -> torch.Tensor:
        return self._checked(readings).float()
