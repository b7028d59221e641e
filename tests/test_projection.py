"""line_projection: hand-worked cases and an independent brute-force reference."""

import numpy as np
import pytest
import torch

from embedrl.embedding import line_projection
from embedrl.embedding.projection import ExactSearch, nearest_two


def ref_projection(x, X, Y, clip=False):
    """Plain numpy, one query at a time, float64."""
    x, X, Y = (np.asarray(a, dtype=np.float64) for a in (x, X, Y))
    out = []
    for q in x:
        d = ((X - q) ** 2).sum(axis=1)
        i1, i2 = np.argsort(d, kind="stable")[:2]
        seg = X[i2] - X[i1]
        den = seg @ seg
        a = 0.0 if den == 0 else (q - X[i1]) @ seg / den
        if clip:
            a = min(max(a, 0.0), 1.0)
        out.append(Y[i1] + a * (Y[i2] - Y[i1]))
    return np.array(out)


# Training set of 3 points on a line in 2D: x' = (0, 0), x'' = (2, 0), far point (10, 10).
X = torch.tensor([[0.0, 0.0], [2.0, 0.0], [10.0, 10.0]])
Y = torch.tensor([[0.0, 1.0], [1.0, 3.0], [5.0, 5.0]])


@pytest.mark.parametrize("q, alpha", [
    ((0.0, 0.4), 0.0),     # nearest (0,0), second (2,0): projection falls on x'
    ((0.9, 0.3), 0.45),    # alpha = 0.9 / 2
    ((1.2, -0.3), 0.6),    # nearest is now (2,0): alpha measured from it, 0.8 / 2 = 0.4 from x''
])
def test_hand_worked_alphas(q, alpha):
    y = line_projection(torch.tensor([q]), X, Y)[0]
    d0 = np.hypot(q[0], q[1])
    d1 = np.hypot(q[0] - 2, q[1])
    if d0 <= d1:  # x' = (0,0), x'' = (2,0), y = y' + alpha (y'' - y')
        want = Y[0] + alpha * (Y[1] - Y[0])
    else:         # x' = (2,0), x'' = (0,0), alpha' = (2 - qx) / 2
        a = (2 - q[0]) / 2
        want = Y[1] + a * (Y[0] - Y[1])
    assert torch.allclose(y, want, atol=1e-6)


def test_alpha_one_and_half():
    Xs = torch.tensor([[0.0], [1.0], [5.0]])
    Ys = torch.tensor([[0.0], [10.0], [50.0]])
    # x = 0.5 is equidistant: nearest by stable order is x' = 0, alpha = 0.5 -> y = 5
    assert line_projection(torch.tensor([[0.5]]), Xs, Ys).item() == pytest.approx(5.0)
    # x = 0.45: x' = 0, x'' = 1, alpha = 0.45 -> 4.5
    assert line_projection(torch.tensor([[0.45]]), Xs, Ys).item() == pytest.approx(4.5)
    # x = 1.0 exactly on x' = 1 (second nearest 0): alpha = 0 -> y' = 10;
    # seen from x' = 0 it would be alpha = 1: the same point, y'' = 10
    assert line_projection(torch.tensor([[1.0]]), Xs, Ys).item() == pytest.approx(10.0)


def test_beyond_the_segment_is_not_clipped_unless_asked():
    Xs = torch.tensor([[0.0, 0.0], [1.0, 0.0], [9.0, 9.0]])
    Ys = torch.tensor([[0.0], [1.0], [2.0]])
    x = torch.tensor([[-0.4, 0.1]])      # nearest (0,0), second (1,0): alpha = -0.4
    assert line_projection(x, Xs, Ys).item() == pytest.approx(-0.4)
    assert line_projection(x, Xs, Ys, clip=True).item() == pytest.approx(0.0)


def test_duplicate_neighbours_give_alpha_zero():
    Xs = torch.tensor([[1.0, 1.0], [1.0, 1.0], [5.0, 5.0]])
    Ys = torch.tensor([[0.3, 0.7], [0.3, 0.7], [1.0, 1.0]])
    y = line_projection(torch.tensor([[1.5, 0.5]]), Xs, Ys)
    assert torch.allclose(y, torch.tensor([[0.3, 0.7]]))
    assert torch.isfinite(y).all()


@pytest.mark.parametrize("n, D, k", [(3000, 72, 2), (500, 24, 5), (130, 6, 10), (7, 3, 2)])
def test_against_reference_on_random_data(n, D, k):
    g = torch.Generator().manual_seed(n + D)
    Xr, Yr = torch.rand(n, D, generator=g), torch.rand(n, k, generator=g)
    x = torch.rand(400, D, generator=g)
    got = line_projection(x, Xr, Yr).numpy()
    np.testing.assert_allclose(got, ref_projection(x, Xr, Yr), atol=1e-5)
    got = line_projection(x, Xr, Yr, clip=True).numpy()
    np.testing.assert_allclose(got, ref_projection(x, Xr, Yr, clip=True), atol=1e-5)


def test_nearest_two_is_exact_on_float64_distances():
    g = torch.Generator().manual_seed(1)
    Xr, x = torch.rand(3000, 72, generator=g), torch.rand(1000, 72, generator=g)
    d = torch.cdist(x.double(), Xr.double())
    want = d.topk(2, dim=1, largest=False).indices
    got = nearest_two(x, Xr, ExactSearch(Xr).candidates(x))
    assert torch.equal(d.gather(1, got), d.gather(1, want))


def test_chunks_change_nothing():
    g = torch.Generator().manual_seed(2)
    Xr, Yr, x = torch.rand(300, 12, generator=g), torch.rand(300, 2, generator=g), \
        torch.rand(1000, 12, generator=g)
    assert torch.equal(line_projection(x, Xr, Yr), line_projection(x, Xr, Yr, chunk_size=7))


def test_bad_shapes():
    with pytest.raises(ValueError, match="shapes do not match"):
        line_projection(torch.rand(3, 4), torch.rand(5, 3), torch.rand(5, 2))
    with pytest.raises(ValueError, match="expects x"):
        line_projection(torch.rand(4), torch.rand(5, 4), torch.rand(5, 2))


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_agrees():
    g = torch.Generator().manual_seed(3)
    Xr, Yr, x = torch.rand(3000, 72, generator=g), torch.rand(3000, 2, generator=g), \
        torch.rand(2048, 72, generator=g)
    cpu = line_projection(x, Xr, Yr)
    gpu = line_projection(x.cuda(), Xr.cuda(), Yr.cuda())
    assert gpu.device.type == "cuda"
    assert (gpu.cpu() - cpu).abs().max() < 1e-4
