"""The approximate fits for many readings against scikit-learn's exact ones.

- Landmark Isomap with every reading a landmark is classical MDS of all geodesics, so
  scikit-learn's Isomap (the reference, no shared code but the k-NN graph's library): the
  same images up to each dimension's sign.  With fewer landmarks it stays close (Procrustes
  disparity, a rotation- and scale-free distance between two configurations).
- Nystroem Kernel PCA with every reading in its basis spans the kernel exactly: scikit-
  learn's KernelPCA images up to sign; with fewer, close.
- ``method=exact`` keeps the cache key that fits had before ``method`` existed.
"""

import numpy as np
import pytest
from scipy.spatial import procrustes

from embedrl.config import UserError
from embedrl.embedding.collect import collect_readings, readings_for
from embedrl.embedding.fitted import key_parts
from embedrl.embedding.isomap import Isomap
from embedrl.embedding.kpca import KernelPCA
from embedrl.embedding.landmark import choose_landmarks
from embedrl.sim import Physics

SMALL = {"arena": "collect", "robots": 16, "pool": 3000, "n_d": 1200, "hold_min": 0.5,
         "hold_max": 2.0, "seed": 0}
APPROXIMATE = [(Isomap, "landmark"), (KernelPCA, "nystroem")]


@pytest.fixture(scope="module")
def readings():
    return readings_for(collect_readings(SMALL, Physics()), 24).double().numpy()


def _same_up_to_sign(a, b):
    signs = np.sign((a * b).sum(axis=0))
    return np.abs(a - b * signs).max() / np.abs(a).max()


@pytest.mark.filterwarnings("ignore:.*connected components")
@pytest.mark.filterwarnings("ignore:the k-NN graph")
@pytest.mark.parametrize("cls, method", APPROXIMATE)
@pytest.mark.parametrize("dim", [2, 5])
def test_every_reading_a_landmark_is_the_exact_fit(readings, cls, method, dim):
    x = readings[:300]
    exact = cls(dim=dim)._embed(x)
    approximate = cls(dim=dim, method=method, landmarks=300)._embed(x)
    assert _same_up_to_sign(exact, approximate) < 1e-6


@pytest.mark.filterwarnings("ignore:.*connected components")
@pytest.mark.filterwarnings("ignore:the k-NN graph")
@pytest.mark.parametrize("cls, method, bound", [(Isomap, "landmark", 0.03),
                                                (KernelPCA, "nystroem", 1e-4)])
def test_fewer_landmarks_stay_close(readings, cls, method, bound):
    """1,200 readings, 200 landmarks (disparity measured when written: Isomap 0.009,
    Kernel PCA 4e-8)."""
    exact = cls(dim=2)._embed(readings)
    approximate = cls(dim=2, method=method, landmarks=200)._embed(readings)
    assert procrustes(exact, approximate)[2] < bound
    again = cls(dim=2, method=method, landmarks=200)._embed(readings)
    assert np.array_equal(approximate, again)                        # seeded


def test_landmarks_are_distinct_sorted_and_seeded():
    a = choose_landmarks(1000, 50, seed=0)
    assert len(set(a.tolist())) == 50 and np.all(np.diff(a) > 0)
    assert np.array_equal(a, choose_landmarks(1000, 50, seed=0))
    assert not np.array_equal(a, choose_landmarks(1000, 50, seed=1))
    assert np.array_equal(choose_landmarks(30, 50, seed=0), np.arange(30))


@pytest.mark.parametrize("cls, method", APPROXIMATE)
def test_an_exact_fit_keeps_its_cache_key(cls, method):
    params = key_parts(cls(dim=2), "digest", [10, 24])["params"]
    assert "method" not in params and "landmarks" not in params
    params = key_parts(cls(dim=2, method=method, landmarks=50), "digest", [10, 24])["params"]
    assert params["method"] == method and params["landmarks"] == 50


@pytest.mark.parametrize("cls, kw, message", [
    (Isomap, {"method": "sparse"}, "method = 'sparse': expected one of exact, landmark"),
    (KernelPCA, {"method": "landmark"}, "method = 'landmark': expected one of exact, nystroem"),
    (Isomap, {"method": "landmark", "landmarks": 2}, "landmarks = 2: expected an integer >= 3"),
    (Isomap, {"method": "landmark", "projection": "native"}, "projection = native"),
])
def test_bad_values_are_named(readings, cls, kw, message):
    with pytest.raises(UserError, match=message):
        cls(dim=2, **kw).fit(readings[:50])


@pytest.mark.parametrize("cls", [Isomap, KernelPCA])
def test_a_fit_pickled_before_method_existed_refits_and_keeps_its_key(readings, cls):
    """A checkpoint's online refits and cache entries hold embeddings pickled before
    ``method``/``landmarks`` existed: they read as exact fits (scripts/identity_check.sh
    resumes such a checkpoint)."""
    import pickle
    old = cls(dim=2).fit(readings[:80])
    del old.__dict__["method"], old.__dict__["landmarks"]
    again = pickle.loads(pickle.dumps(old))
    assert key_parts(again, "d", [80, 24]) == key_parts(cls(dim=2), "d", [80, 24])
    assert again.fit(readings[:60]).Y_.shape == (60, 2)
