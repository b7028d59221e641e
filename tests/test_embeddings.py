"""One contract, tested for every registered embedding, plugins included."""

import inspect

import numpy as np
import pytest
import torch

from embedrl.embedding import (
    Embedding,
    EmbeddingCheckError,
    available,
    check_embedding,
    make_embedding,
)
from embedrl.embedding.check import CHECKS
from embedrl.embedding.collect import collect_readings, readings_for
from embedrl.sim import Physics

NAMES = sorted(available())
SMALL = {"arena": "collect", "robots": 16, "pool": 3000, "n_d": 400, "hold_min": 0.5,
         "hold_max": 2.0, "seed": 0}


@pytest.fixture(scope="module")
def readings():
    return readings_for(collect_readings(SMALL, Physics()), 24)


# Embeddings fitted by many iterations train shorter here: the same code, a tenth the time.
SHORT = {"umap": {"n_epochs": 30}, "autoencoder": {"epochs": 30}}


def build(name, dim=2, **kw):
    return make_embedding(name, dim=None if name == "identity" else dim,
                          **(SHORT.get(name, {}) | kw))


def test_builtins_and_example_plugins_are_registered():
    assert {"identity", "isomap", "kpca", "umap", "autoencoder", "pca", "lle",
            "laplacian"} <= set(NAMES)


# the parameters that ask for more readings, each drawn where the embedding has it
FEW_READINGS = {"n_neighbors": (1, 2, 3, 5, 9), "landmarks": (2, 3, 5),
                "method": ("landmark", "nystroem")}


@pytest.mark.parametrize("name", NAMES)
def test_too_few_readings_are_refused_in_one_line_and_enough_fit(name, readings, tally):
    """Drawn (parameters, readings count) of every registered embedding: either its
    ``check_readings`` refuses the count in one line naming it (``fit`` and the config's
    check run it), or a fit on that many readings gives its images; never the backend's
    own error from deep in the fit (scikit-learn's 'Expected n_neighbors < n_samples_fit',
    scipy's 'k >= N')."""
    from embedrl.config import UserError
    rng = np.random.default_rng(sum(map(ord, name)))
    params = build(name).get_params()
    drawn = 0
    for _ in range(12):
        kw = {k: rng.choice(v).item() for k, v in FEW_READINGS.items() if k in params}
        if kw.get("method") not in (None, *_methods(name)):
            kw.pop("method")
        dim = None if name == "identity" else int(rng.integers(1, 5))
        n = int(rng.integers(2, 12))
        try:
            emb = build(name, dim=dim, **kw)
            emb._check_params(24)
        except UserError:
            continue                           # a parameter refused alone: not this test's
        X = readings[torch.from_numpy(rng.choice(len(readings), n, replace=False))]
        need, why = emb.min_readings()
        try:
            emb.fit(X)
        except UserError as error:    # too few, or what only these readings tell (one line)
            assert "\n" not in str(error), (name, kw, n, str(error))
            if n < need:
                assert str(error) == f"training readings = {n}: {type(emb).__name__} with " \
                                     f"{why} needs at least {need} training readings"
        else:
            assert n >= need and emb.Y_.shape == (n, emb.dim), (name, kw, n)
        drawn += 1
    assert drawn >= 3
    tally["bad input: embeddings fitted on too few readings (or enough)"] += drawn


def _methods(name: str) -> tuple[str, ...]:
    from embedrl.embedding.isomap import METHODS as ISOMAP
    from embedrl.embedding.kpca import METHODS as KPCA
    return {"isomap": ISOMAP, "kpca": KPCA}.get(name, ())


@pytest.mark.parametrize("name", NAMES)
def test_every_registered_embedding_passes_check_embedding(name, readings, tally):
    """The plugin authors' conformance check (``check_embedding``), on every registered
    embedding: no work in __init__, fit returns self and sets the fitted attributes, the
    same images twice, transform's shapes and range, training readings to their own
    images, clear errors for wrong feature counts and NaN or inf, a stable cache key,
    pickling, CUDA where there is one."""
    emb = build(name)
    assert not [k for k in vars(emb) if k.endswith("_")]
    with pytest.raises(RuntimeError, match="not fitted"):
        emb.transform(torch.rand(3, 24))
    results = check_embedding(emb, readings)
    assert set(results) == set(CHECKS)
    skipped = {k for k, v in results.items() if v != "passed"}
    assert skipped <= {"moves_to_cuda"} and (torch.cuda.is_available() or skipped)
    tally["plugins: registered embeddings passing check_embedding"] += 1


class WrongShape(Embedding):
    """A broken plugin: its images have one dimension too many."""

    def _embed(self, X):
        return X[:, : self.dim + 1]


class Constant(Embedding):
    """A broken plugin: its transform ignores the readings."""

    def _embed(self, X):
        return X[:, : self.dim]

    def transform(self, readings):
        return torch.full((len(readings), self.dim), 0.5)


class Restless(Embedding):
    """A broken plugin: each fit draws its own random images."""

    def _embed(self, X):
        return np.random.default_rng().random((X.shape[0], self.dim))


class Busy(Embedding):
    """A broken plugin: it fits in __init__."""

    def __init__(self, dim=2, **kw):
        super().__init__(dim=dim, **kw)
        self.components_ = np.eye(dim)

    def _embed(self, X):
        return X[:, : self.dim]


@pytest.mark.parametrize("cls, message", [
    (WrongShape, r"fit_returns_self: ValueError: WrongShape._embed returned \[400, 3\], "
                 r"expected \[400, 2\]"),
    (Constant, "training_readings_translate: training readings translate to images up to"),
    (Restless, "deterministic: two fits on the same readings gave different images"),
    (Busy, r"no_work_in_init: __init__ set fitted attributes \['components_'\]")])
def test_a_broken_plugin_fails_check_embedding_with_a_line_naming_the_check(cls, message,
                                                                             readings, tally):
    with pytest.raises(EmbeddingCheckError, match=message) as info:
        check_embedding(cls, readings)
    assert "\n" not in str(info.value)
    tally["plugins: broken plugins failing check_embedding with one line"] += 1


def test_the_cache_key_is_the_same_in_a_fresh_process(readings):
    """The fit's cache key (class, parameters, readings) computed again in another Python
    process: a key that held an object's address or a set would differ."""
    results = check_embedding(build("pca"), readings, across_processes=True)
    assert results["cache_key_stable"] == "passed"

    class Unstable(Embedding):
        def __init__(self, dim=2, helper=None, **kw):
            super().__init__(dim=dim, **kw)
            self.helper = helper

        def _embed(self, X):
            return X[:, : self.dim]
    with pytest.raises(EmbeddingCheckError, match="cache_key_stable: get_params"):
        check_embedding(Unstable(helper=object()), readings)


@pytest.mark.parametrize("name", NAMES)
def test_native_projection_where_available(name, readings):
    emb = build(name, projection="native").fit(readings)
    has_native = type(emb)._native is not Embedding._native
    if not has_native:
        with pytest.raises(NotImplementedError, match="projection='line'"):
            emb.transform(readings[:5])
        return
    y = emb.transform(readings[:20])
    assert y.shape == (20, emb.dim)
    if name in ("identity", "pca", "kpca", "isomap"):
        # on the training readings themselves the backend's map gives their images
        assert torch.allclose(y, emb.Y_[:20], atol=1e-3)


def test_approximate_neighbours_mostly_agree(readings):
    exact = build("isomap").fit(readings)
    approx = build("isomap", neighbors="approx").fit(readings)
    q = readings[:300] * 0.95 + 0.02
    same = (exact.transform(q) == approx.transform(q)).all(dim=1).float().mean()
    assert same > 0.9


def test_bad_params(readings):
    with pytest.raises(ValueError, match="dim = 30 must be"):
        make_embedding("isomap", dim=30).fit(readings)
    with pytest.raises(ValueError, match="identity keeps every sensor"):
        make_embedding("identity", dim=2).fit(readings)
    with pytest.raises(ValueError, match="projection = 'magic'"):
        make_embedding("kpca", dim=2, projection="magic").fit(readings)
    with pytest.raises(ValueError, match="unknown embedding 'tsne'"):
        make_embedding("tsne", dim=2)
    if "umap" in NAMES:                 # constraints umap-learn would check late, or not
        with pytest.raises(ValueError, match="min_dist = -1"):
            make_embedding("umap", dim=2, min_dist=-1).fit(readings)
        with pytest.raises(ValueError, match="random_state = None"):
            type(make_embedding("umap"))(dim=2, random_state=None).fit(readings)


@pytest.mark.skipif("umap" not in NAMES, reason="umap-learn not installed")
def test_umap_asks_for_the_layout_results_embeddings_used(readings):
    """umap-learn 0.6 warns that its default layout will change; embedding=umap names the
    0.5 pipeline, so a later umap-learn cannot change a fit: the same images as 0.6's
    default (that pipeline), and no warning."""
    import warnings

    import umap
    X = np.asarray(readings[:300], dtype=np.float64)
    with warnings.catch_warnings():
        warnings.simplefilter("error", FutureWarning)
        ours = build("umap")._embed(X)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        default = umap.UMAP(n_components=2, n_epochs=30, random_state=0,
                            n_jobs=1).fit_transform(X)
    assert ours.tobytes() == default.tobytes()


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
@pytest.mark.parametrize("name", NAMES)
def test_cuda_agrees_with_cpu(name, readings):
    emb = build(name).fit(readings)
    q = readings[:256] * 0.9 + 0.05
    cpu = emb.transform(q)
    gpu = emb.transform(q.cuda())
    assert gpu.device.type == "cuda"
    np.testing.assert_allclose(gpu.cpu().numpy(), cpu.numpy(), atol=1e-4)


def test_subclass_signature_is_sklearn_like():
    for name in NAMES:
        cls = type(build(name))
        sig = inspect.signature(cls.__init__)
        assert all(p.default is not p.empty or p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL)
                   for n, p in sig.parameters.items() if n != "self")


def _arrays(obj, path="", seen=None, depth=0):
    """Every array a fitted object holds (its attributes, its estimator's, ...), by path."""
    seen = set() if seen is None else seen
    if id(obj) in seen or depth > 6:
        return {}
    seen.add(id(obj))
    if isinstance(obj, np.ndarray | torch.Tensor):
        return {path: np.asarray(obj)}
    out = {}
    if isinstance(obj, dict):
        items = obj.items()
    elif isinstance(obj, list | tuple):
        items = enumerate(obj)
    elif hasattr(obj, "__dict__") and not isinstance(obj, type) and not callable(obj):
        items = vars(obj).items()
    else:
        return {}
    for key, value in items:
        out.update(_arrays(value, f"{path}.{key}", seen, depth + 1))
    return out


@pytest.mark.parametrize("name", NAMES)
def test_a_fit_is_the_same_bytes_whatever_numpy_s_global_generator_holds(name, readings):
    """A fit may draw only from its own seeds: two fits, after numpy's global generator was
    seeded differently, hold the same arrays bit for bit (scikit-learn's Isomap draws its
    ARPACK start from the global generator: each process's fit used to differ), and the
    global generator is left as it was."""
    fits = []
    for seed in (1, 2):
        np.random.seed(seed)
        fits.append(_arrays(build(name).fit(readings)))
        assert np.random.get_state()[1][0] == np.random.RandomState(seed).get_state()[1][0]
    first, second = fits
    assert first.keys() == second.keys() and first
    for path in first:
        if not path.endswith("fit_seconds_"):
            assert first[path].tobytes() == second[path].tobytes(), path


def test_the_kernels_umap_compiles_without_a_cache_are_cached():
    """umap-learn compiles its exact neighbours, ``smooth_knn_dist`` and the membership
    strengths without ``cache=True``: every process that fitted UMAP compiled them again
    (some 10 to 15 s of CPU).  embedrl caches them as numba caches the rest."""
    pytest.importorskip("umap")
    from numba.core.caching import NullCache

    from embedrl.embedding.umap import _umap
    umap = _umap()
    for kernel in (umap.utils.fast_knn_indices, umap.umap_.smooth_knn_dist,
                   umap.umap_.compute_membership_strengths):
        assert not isinstance(kernel._cache, NullCache), kernel
