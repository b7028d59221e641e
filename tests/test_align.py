"""The similarity alignment of refitted embeddings against known transforms."""

import numpy as np
import pytest
from scipy.stats import ortho_group

from embedrl.embedding.align import fit_similarity, mean_distance


@pytest.mark.parametrize("k", [2, 5, 10])
@pytest.mark.parametrize("reflect", [False, True])
def test_recovers_a_known_similarity(k, reflect):
    rng = np.random.default_rng(k + reflect)
    source = rng.random((300, k))
    rotation = ortho_group.rvs(k, random_state=rng)
    if (np.linalg.det(rotation) < 0) != reflect:
        rotation[:, 0] *= -1                       # a reflection, or a proper rotation
    scale, shift = 2.5, rng.standard_normal(k)
    target = scale * source @ rotation + shift
    fit = fit_similarity(source, target)
    assert fit.scale == pytest.approx(scale, rel=1e-10)
    np.testing.assert_allclose(fit.rotation, rotation, atol=1e-10)
    np.testing.assert_allclose(fit.shift, shift, atol=1e-10)
    assert mean_distance(fit.apply(source), target) < 1e-10
    # with noise the map is still close, and never worse than leaving the images where they are
    noisy = target + 0.01 * rng.standard_normal(target.shape)
    fit = fit_similarity(source, noisy)
    assert fit.scale == pytest.approx(scale, rel=1e-2)
    noise = mean_distance(target, noisy)            # what the true transform leaves
    assert mean_distance(fit.apply(source), noisy) < 1.05 * noise < mean_distance(source, noisy)


def test_bad_shapes():
    with pytest.raises(ValueError, match=r"\[3, 2\] and \[3, 3\]"):
        fit_similarity(np.zeros((3, 2)), np.zeros((3, 3)))
