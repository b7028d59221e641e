"""The Instance-Based Policy (Miyamae et al.; paper section III).

A genome is ``I`` instances, each a state part ``s_i`` (``state_dim`` numbers, a point in
the embedded input space) and an action part ``a_i``, laid out instance by instance:
``[s_1, a_1, s_2, a_2, ...]``.  For an input ``y`` the nearest instance (Euclidean; the
first on ties) is activated and its action, clipped to [0, 1], is taken.
"""

from __future__ import annotations

import torch

from embedrl.config import UserError


class IBP(torch.nn.Module):
    """Instance-Based Policy over flat genomes, batched over individuals and inputs.

    Parameters
    ----------
    n_instances : int
        ``I`` (the paper: 5).
    state_dim : int
        ``n_s``, the embedding's dimension.
    action_dim : int
        ``n_a`` (the paper: 1, the turn command).
    """

    def __init__(self, n_instances: int = 5, state_dim: int = 2, action_dim: int = 1):
        super().__init__()
        for name, v in (("n_instances", n_instances), ("state_dim", state_dim),
                        ("action_dim", action_dim)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise UserError(f"policy.{name} = {v!r}: expected an integer >= 1")
        self.n_instances = n_instances
        self.state_dim = state_dim
        self.action_dim = action_dim

    @property
    def n_params(self) -> int:
        """Genome length ``(n_s + n_a) * I``: 15, 30 or 55 in the paper."""
        return (self.state_dim + self.action_dim) * self.n_instances

    def split(self, genomes: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """genomes [..., n_params] -> states [..., I, n_s], actions [..., I, n_a]."""
        if genomes.shape[-1] != self.n_params:
            raise ValueError(f"genomes have {genomes.shape[-1]} parameters; this IBP needs "
                             f"{self.n_params} = ({self.state_dim} + {self.action_dim}) x "
                             f"{self.n_instances}")
        inst = genomes.reshape(*genomes.shape[:-1], self.n_instances,
                               self.state_dim + self.action_dim)
        return inst[..., : self.state_dim], inst[..., self.state_dim:]

    def act(self, genomes: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        """Actions [P, B] (n_a = 1) or [P, B, n_a] for inputs y [P, B, n_s] and genomes [P, n]."""
        states, actions = self.split(genomes)                        # [P, I, k], [P, I, a]
        d2 = ((y[:, :, None, :] - states[:, None, :, :]) ** 2).sum(dim=-1)   # [P, B, I]
        winner = d2.argmin(dim=-1)                                   # [P, B]
        chosen = actions.gather(1, winner[..., None].expand(-1, -1, self.action_dim))
        chosen = chosen.clamp(0.0, 1.0)
        return chosen[..., 0] if self.action_dim == 1 else chosen

    def act_per_robot(self, genomes: torch.Tensor, owner: torch.Tensor,
                      y: torch.Tensor) -> torch.Tensor:
        """Actions [M] for M robots of mixed individuals (what the simulator batch needs).

        genomes [P, n]; owner [M] index of each robot's genome; y [M, n_s]."""
        states, actions = self.split(genomes[owner])                 # [M, I, k], [M, I, a]
        d2 = ((y[:, None, :] - states) ** 2).sum(dim=-1)             # [M, I]
        winner = d2.argmin(dim=-1)
        chosen = actions[torch.arange(owner.shape[0], device=owner.device), winner]
        chosen = chosen.clamp(0.0, 1.0)
        return chosen[:, 0] if self.action_dim == 1 else chosen

    forward = act

    def extra_repr(self) -> str:
        """The sizes torch's ``repr`` shows."""
        return (f"n_instances={self.n_instances}, state_dim={self.state_dim}, "
                f"action_dim={self.action_dim}, n_params={self.n_params}")
