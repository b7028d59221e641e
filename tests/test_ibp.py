"""IBP: genome layout and activation, on hand-worked cases."""

import pytest
import torch

from embedrl.policy import IBP


def test_n_params_matches_the_paper():
    assert IBP(5, 2).n_params == 15 and IBP(5, 5).n_params == 30 and IBP(5, 10).n_params == 55


def test_layout_is_instance_by_instance():
    pol = IBP(n_instances=3, state_dim=2)
    g = torch.tensor([[1.0, 2.0, 0.1, 3.0, 4.0, 0.2, 5.0, 6.0, 0.3]])
    states, actions = pol.split(g)
    assert states[0].tolist() == [[1, 2], [3, 4], [5, 6]]
    assert actions[0, :, 0].tolist() == pytest.approx([0.1, 0.2, 0.3])


def test_nearest_instance_is_activated_and_clipped():
    pol = IBP(n_instances=3, state_dim=2)
    # instances at (0,0) -> 0.2, (1,0) -> 1.7 (clipped to 1), (0,1) -> -0.5 (clipped to 0)
    g = torch.tensor([[0.0, 0.0, 0.2, 1.0, 0.0, 1.7, 0.0, 1.0, -0.5]])
    y = torch.tensor([[[0.1, 0.1], [0.9, 0.2], [0.2, 0.8], [0.45, 0.0]]])
    assert pol.act(g, y)[0].tolist() == pytest.approx([0.2, 1.0, 0.0, 0.2])


def test_tie_goes_to_the_first_instance():
    pol = IBP(n_instances=2, state_dim=1)
    g = torch.tensor([[0.0, 0.3, 1.0, 0.9]])
    assert pol.act(g, torch.tensor([[[0.5]]])).item() == pytest.approx(0.3)


def test_batched_over_individuals_and_per_robot_agree():
    pol = IBP(5, 3)
    gen = torch.Generator().manual_seed(0)
    genomes = torch.rand(4, pol.n_params, generator=gen) * 1.4 - 0.2
    y = torch.rand(4, 50, 3, generator=gen)
    batched = pol.act(genomes, y)
    assert batched.shape == (4, 50) and ((batched >= 0) & (batched <= 1)).all()
    owner = torch.arange(4).repeat_interleave(50)
    flat = pol.act_per_robot(genomes, owner, y.reshape(-1, 3))
    assert torch.equal(flat.view(4, 50), batched)
    # each individual acts alone exactly as in the batch
    for p in range(4):
        assert torch.equal(pol.act(genomes[p:p + 1], y[p:p + 1])[0], batched[p])


def test_bad_genomes_and_params():
    with pytest.raises(ValueError, match="genomes have 14 parameters; this IBP needs 15"):
        IBP(5, 2).act(torch.zeros(1, 14), torch.zeros(1, 1, 2))
    with pytest.raises(ValueError, match="policy.n_instances = 0"):
        IBP(0, 2)
