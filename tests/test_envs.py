"""EmbedReadings: an embedrl embedding in front of a torchrl agent."""

import pytest
import torch
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from embedrl.embedding import make_embedding
from embedrl.envs import EmbedReadings, SonarEnv

SMALL = ["collect.pool=3000", "collect.n_d=400"]


@pytest.fixture(scope="module")
def isomap24():
    return EmbedReadings.from_cache("isomap", sensors=24, dim=2, overrides=SMALL)


@pytest.mark.parametrize("device", ["cpu", pytest.param("cuda", marks=pytest.mark.skipif(
    not torch.cuda.is_available(), reason="no GPU here"))])
def test_transformed_env_passes_check_env_specs(isomap24, device):
    # the embedding follows the readings to their device (Embedding.transform)
    env = TransformedEnv(SonarEnv("one_obstacle", sensors=24, batch_size=[6], device=device),
                         EmbedReadings(isomap24.embedding))
    check_env_specs(env)
    spec = env.observation_spec["embedded"]
    assert spec.shape == (6, 2) and spec.dtype == torch.float32


def test_embedded_observation_is_the_embeddings_transform(isomap24):
    env = TransformedEnv(SonarEnv("two_obstacles", sensors=24, batch_size=[5]), isomap24)
    td = env.rollout(40, lambda td: td.set("action", torch.full((5, 1), 0.8)))
    assert td["embedded"].shape == (5, 40, 2)         # [robots, steps, dim]
    for key in ("embedded", ("next", "embedded")):
        raw = td["sonar" if key == "embedded" else ("next", "sonar")]
        want = isomap24.embedding.transform(raw.reshape(-1, 24)).reshape(5, 40, 2)
        assert torch.equal(td[key], want.to(td[key].dtype))


def test_a_bounded_spec_where_the_translation_cannot_leave_the_box():
    readings = torch.rand(300, 6)
    clipped = make_embedding("pca", dim=2, clip_alpha=True).fit(readings)
    env = TransformedEnv(SonarEnv("empty", sensors=6, batch_size=[3]), EmbedReadings(clipped))
    check_env_specs(env)
    spec = env.observation_spec["embedded"]
    assert float(spec.space.low.min()) == 0.0 and float(spec.space.high.max()) == 1.0
    td = env.rollout(20, lambda td: td.set("action", torch.full((3, 1), 0.2)))
    assert all(spec.is_in(td["embedded"][:, t]) for t in range(20))


def test_wrong_width_and_unfitted_embeddings_are_clear_errors(isomap24):
    with pytest.raises(ValueError, match="is 72 wide, but the embedding was fitted on 24"):
        env = TransformedEnv(SonarEnv("empty", sensors=72, batch_size=[2]), isomap24)
        assert env.observation_spec is None     # the spec is built on first use: raises
    with pytest.raises(ValueError, match="needs a fitted embedding"):
        EmbedReadings(make_embedding("isomap", dim=2))
