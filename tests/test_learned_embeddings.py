"""The embeddings learned in torch (autoencoder) and by umap-learn, and the measures of a fit.

check_embedding (test_embeddings.py) already runs on both (umap's determinism, shapes and
native map included); here what is the autoencoder's: the same
bytes of a fit whatever the thread count, the native map as a torch module on the
reference loop, the loss curve, and the measures against hand-worked cases."""

import math

import numpy as np
import pytest
import torch

from embedrl.config import compose
from embedrl.embedding import make_embedding
from embedrl.embedding.base import Embedding
from embedrl.embedding.measures import measure_fit
from embedrl.evolution.validate import validate


def _readings(n=300, d=12, seed=0):
    g = torch.Generator().manual_seed(seed)
    t = torch.rand(n, 1, generator=g) * 6.28           # a circle of readings in d sensors
    phase = torch.linspace(0, 6.28, d)
    return (0.5 + 0.4 * torch.cos(t - phase)).float()


def _small_autoencoder(**kw):
    params = dict(dim=2, hidden=[16], epochs=40, batch_size=64) | kw
    return make_embedding("autoencoder", **params)


def test_an_autoencoder_fit_is_the_same_bytes_on_one_and_on_two_threads():
    X = _readings()
    before = torch.get_num_threads()
    fits = []
    try:
        for threads in (1, 2, 1):
            torch.set_num_threads(threads)
            fits.append(_small_autoencoder().fit(X))
    finally:
        torch.set_num_threads(before)
    for fit in fits[1:]:
        assert fit.Y_.numpy().tobytes() == fits[0].Y_.numpy().tobytes()
        for name, weights in fits[0].encoder_.state_dict().items():
            assert fit.encoder_.state_dict()[name].numpy().tobytes() == weights.numpy().tobytes()
        assert fit.loss_curve_ == fits[0].loss_curve_
    other = _small_autoencoder(seed=1).fit(X)
    assert not torch.equal(other.Y_, fits[0].Y_)


def test_a_fit_leaves_the_global_generator_alone():
    torch.manual_seed(123)
    expected = torch.rand(3)
    torch.manual_seed(123)
    _small_autoencoder(epochs=2).fit(_readings(n=50))
    assert torch.equal(torch.rand(3), expected)


def test_the_autoencoder_learns_and_keeps_its_curve():
    emb = _small_autoencoder(epochs=150).fit(_readings())
    curve = emb.loss_curve_
    assert len(curve) == 150 and all(math.isfinite(v) for v in curve)
    assert curve[-1] < 0.25 * curve[0]
    # a circle through 12 sensors is two numbers: 2 dims reconstruct it far better than
    # predicting every reading's mean (the variance of cos, 0.4^2 / 2)
    assert emb.reconstruction_error_ < 0.2 * 0.08


def test_native_images_are_the_encoders_on_cpu_and_the_device():
    X = _readings()
    emb = _small_autoencoder(projection="native").fit(X)
    new = _readings(n=40, seed=5)
    by_hand = emb.encoder_(new).detach().numpy()
    by_hand = (by_hand - emb.y_min_) / emb.y_range_
    assert np.allclose(emb.transform(new).numpy(), by_hand, atol=1e-6)
    assert np.allclose(emb.transform(X).numpy(), emb.Y_.numpy(), atol=1e-6)
    if torch.cuda.is_available():
        assert torch.allclose(emb.transform(new.cuda()).cpu(), emb.transform(new), atol=1e-5)


class _EncoderByHand(Embedding):
    """The fitted autoencoder's encoder, called by hand: an independent path to the images."""

    def __init__(self, fitted=None, **kw):
        super().__init__(**kw)
        self.fitted = fitted

    def _embed(self, X):
        raise NotImplementedError

    def transform(self, readings):
        f = self.fitted
        with torch.no_grad():
            raw = f.encoder_(readings.float())
        return ((raw - torch.as_tensor(f.y_min_).float()) / torch.as_tensor(f.y_range_).float())


def test_native_runs_on_the_reference_loop_and_gives_the_encoders_fitness():
    from embedrl.evolution.engine import Engine
    from embedrl.evolution.evaluate import evaluate
    from embedrl.evolution.loop import first_population
    from embedrl.evolution.spec import RunSpec
    from embedrl.policy import IBP
    from embedrl.sim import Arena, Physics

    cfg = compose(["embedding=autoencoder", "sensors=12", "embedding.projection=native",
                   "embedding.epochs=20", "collect.pool=1000", "collect.n_d=200"])
    validate(cfg)
    emb, _ = RunSpec.from_config(cfg).fitted_embedding()
    arena = Arena.from_config(cfg.arena)
    physics = Physics(max_steps=150)
    policy = IBP(5, emb.dim)
    _, genomes = first_population(cfg.es, policy.n_params, cfg.seed, 1)
    hand = _EncoderByHand(emb, dim=2)
    hand.n_features_in_ = 12
    a = evaluate(genomes, arena=arena, sensors=12, embedding=emb, policy=policy, physics=physics,
                 engine=Engine(kind="auto"))
    b = evaluate(genomes, arena=arena, sensors=12, embedding=hand, policy=policy, physics=physics,
                 engine=Engine(kind="reference"))
    assert a.engine == "reference"
    assert torch.equal(a.fitness, b.fitness)


def test_the_config_check_refuses_bad_widths_and_epochs():
    for override, message in [("embedding.hidden=[64,0]", "hidden = [64, 0]"),
                              ("embedding.epochs=0", "epochs = 0"),
                              ("embedding.epochs=2.5", "epochs = 2.5"),
                              ("embedding.activation=swish", "activation = 'swish'"),
                              ("embedding.lr=-1", "lr = -1")]:
        with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
            validate(compose(["embedding=autoencoder", override]))


class _FirstTwo(Embedding):
    """The first two readings as the images: exact where the readings lie in that plane."""

    def _embed(self, X):
        return X[:, :2]


def test_measures_on_hand_worked_fits():
    g = torch.Generator().manual_seed(0)
    plane = torch.zeros(200, 5)
    plane[:, :2] = torch.rand(200, 2, generator=g)
    plane[0, :2], plane[1, :2] = 0.0, 1.0      # each axis spans [0, 1]: the scaling is none
    m = measure_fit(_FirstTwo(dim=2).fit(plane), plane)
    assert m["trustworthiness"] == pytest.approx(1.0) and m["continuity"] == pytest.approx(1.0)
    assert math.isnan(m["reconstruction_mse"]) and math.isnan(m["native_gap_mean"])
    assert m["fit_seconds"] >= 0
    # the plane seen through the wrong two of five noisy axes: neighbours lost both ways
    noisy = torch.rand(200, 5, generator=g)
    m = measure_fit(_FirstTwo(dim=2).fit(noisy), noisy)
    assert m["trustworthiness"] < 0.9 and m["continuity"] < 0.9


def test_pca_measures_its_reconstruction_and_native_gap():
    X = _readings(n=300, d=12)
    emb = make_embedding("pca", dim=2).fit(X)
    m = measure_fit(emb, X, held_out=_readings(n=100, seed=9))
    # a circle's readings are a plane in 12 dims: PCA to 2 keeps all of it
    assert m["reconstruction_mse"] < 1e-10
    assert m["trustworthiness"] > 0.99
    assert 0 <= m["native_gap_mean"] <= m["native_gap_p95"] < 0.05
