"""The "isomorphism mechanism" of the paper's future work (section VII; issue 10): after an
embedding is refitted on new readings, map its images onto the old ones by a similarity
transform, so that an instance position ``s_i`` in a genome keeps pointing at the same
situations.

The transform (rotation or reflection, one scale, a shift) is fitted on the readings both
training sets share: orthogonal Procrustes (``scipy.linalg.orthogonal_procrustes``) on the
centred images gives the rotation; the scale that then minimises the squared error is the
sum of the singular values over the source's squared norm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import orthogonal_procrustes


@dataclass
class Similarity:
    """``y -> scale * y @ rotation + shift`` on images [n, k]."""

    scale: float
    rotation: np.ndarray      # [k, k] orthogonal
    shift: np.ndarray         # [k]

    def apply(self, images: np.ndarray) -> np.ndarray:
        return self.scale * np.asarray(images, dtype=np.float64) @ self.rotation + self.shift


def fit_similarity(source: np.ndarray, target: np.ndarray) -> Similarity:
    """The similarity transform that best maps ``source`` [n, k] onto ``target`` [n, k]
    (least squares; rows are the same readings' images before and after a refit)."""
    source = np.asarray(source, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    if source.shape != target.shape or source.ndim != 2 or len(source) < 2:
        raise ValueError(f"fit_similarity needs two [n >= 2, k] arrays of one shape; got "
                         f"{list(source.shape)} and {list(target.shape)}")
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    a, b = source - mu_s, target - mu_t
    rotation, singular_sum = orthogonal_procrustes(a, b)
    norm2 = float((a * a).sum())
    scale = singular_sum / norm2 if norm2 > 0 else 1.0
    return Similarity(float(scale), rotation, mu_t - scale * mu_s @ rotation)


def mean_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Mean Euclidean distance between corresponding rows (how far images moved)."""
    return float(np.linalg.norm(np.asarray(a, float) - np.asarray(b, float), axis=1).mean())
