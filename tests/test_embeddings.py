"""One contract, tested for every registered embedding, plugins included."""

import inspect
import pickle

import numpy as np
import pytest
import torch

from embedrl.embedding import Embedding, available, make_embedding
from embedrl.embedding.collect import collect_readings, readings_for
from embedrl.sim import Physics

NAMES = sorted(available())
SMALL = {"arena": "collect", "robots": 16, "pool": 3000, "n_d": 400, "hold_min": 0.5,
         "hold_max": 2.0, "seed": 0}


@pytest.fixture(scope="module")
def readings():
    return readings_for(collect_readings(SMALL, Physics()), 24)


def build(name, dim=2, **kw):
    return make_embedding(name, dim=None if name == "identity" else dim, **kw)


def test_builtins_and_example_plugins_are_registered():
    assert {"identity", "isomap", "kpca", "pca", "lle", "laplacian"} <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_no_work_in_init_and_params_kept(name):
    emb = build(name)
    assert isinstance(emb, Embedding)
    assert not [k for k in vars(emb) if k.endswith("_")]  # nothing fitted yet
    params = emb.get_params()
    assert "dim" in params and "projection" in params
    with pytest.raises(RuntimeError, match="not fitted"):
        emb.transform(torch.rand(3, 24))


@pytest.mark.parametrize("name", NAMES)
def test_fit_transform_contract(name, readings):
    emb = build(name)
    assert emb.fit(readings) is emb
    k = emb.dim
    assert emb.X_.shape == readings.shape and emb.Y_.shape == (readings.shape[0], k)
    assert emb.Y_.min() >= 0 and emb.Y_.max() <= 1
    assert torch.allclose(emb.Y_.amin(0), torch.zeros(k), atol=1e-6) or name == "identity"
    # training readings translate to their own images (each is its own nearest neighbour)
    assert torch.allclose(emb.transform(readings[:50]), emb.Y_[:50], atol=1e-5)
    new = torch.rand(200, readings.shape[1]).clamp(0.2, 1.0)
    y = emb.transform(new)
    assert y.shape == (200, k) and y.dtype == torch.float32 and torch.isfinite(y).all()
    assert y.min() > -1.0 and y.max() < 2.0  # about [0, 1]: out-of-sample may overshoot


@pytest.mark.parametrize("name", NAMES)
def test_deterministic_and_picklable(name, readings):
    a = build(name).fit(readings)
    b = build(name).fit(readings)
    assert torch.equal(a.Y_, b.Y_)
    q = readings[:64] * 0.97
    c = pickle.loads(pickle.dumps(a))
    assert torch.equal(c.transform(q), a.transform(q))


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
    with pytest.raises(ValueError, match="unknown embedding 'umap'"):
        make_embedding("umap", dim=2)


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
