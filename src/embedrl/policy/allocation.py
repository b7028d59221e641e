"""Evolved sensor allocation: the baseline the paper asks for (section VII, issue 10).

The paper's claim is that with manifold learning "we do not have to consider the allocation
of sensors anymore".  The comparison it leaves open evolves where a few sonars point.  A
genome here is ``k`` direction genes followed by the usual IBP genome over those ``k`` raw
readings (state dim ``k``, no embedding): ``[g_1 .. g_k, s_1, a_1, s_2, a_2, ...]``.

Gene ``g_i`` puts sensor ``i`` at ``2 pi (i / k + g_i - 0.5)`` from the heading, so at
CMA-ES's start (``x0 = 0.5``) the sensors sit where IBP.k's equiangular ones do, and one
unit of a gene is one full turn.  Each robot casts its own genome's rays (``cast_sonar``'s
``directions``).
"""

from __future__ import annotations

import math

import torch

from embedrl.config import UserError
from embedrl.policy.ibp import IBP

MAX_SENSORS = 72


class Allocation(torch.nn.Module):
    """``k`` evolved sensor directions and an IBP over their readings.

    Parameters
    ----------
    k : int
        Sensors, 1 to 72.
    n_instances : int
        ``I`` of the IBP (the paper: 5).
    """

    def __init__(self, k: int = 4, n_instances: int = 5):
        super().__init__()
        if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= MAX_SENSORS:
            raise UserError(f"policy.k = {k!r}: expected an integer from 1 to {MAX_SENSORS} "
                             "(the sensors whose directions evolve)")
        self.k = k
        self.ibp = IBP(n_instances, state_dim=k)
        self.n_instances = n_instances
        self.state_dim = k

    @property
    def n_params(self) -> int:
        """``k`` direction genes + the IBP's ``(k + 1) I``."""
        return self.k + self.ibp.n_params

    def directions(self, genomes: torch.Tensor) -> torch.Tensor:
        """Sensor angles relative to the heading [G, k] (rad) of genomes [G, n_params]."""
        if genomes.shape[-1] != self.n_params:
            raise ValueError(f"genomes have {genomes.shape[-1]} parameters; Alloc.{self.k} "
                             f"needs {self.n_params} = {self.k} directions + "
                             f"{self.ibp.n_params} IBP")
        slots = torch.arange(self.k, device=genomes.device, dtype=torch.float64)
        # written as sensor_offsets writes the equiangular angles, so that genes of 0.5 give
        # exactly IBP.k's sensors
        equiangular = 2.0 * math.pi * slots / self.k
        return (equiangular + 2.0 * math.pi * (genomes[..., : self.k].double() - 0.5)
                ).to(genomes.dtype)

    def ibp_genomes(self, genomes: torch.Tensor) -> torch.Tensor:
        """The IBP part [G, (k + 1) I]."""
        return genomes[..., self.k:]

    def act_per_robot(self, genomes: torch.Tensor, owner: torch.Tensor,
                      y: torch.Tensor) -> torch.Tensor:
        """Actions [M] for robots of mixed genomes, from their raw readings y [M, k]."""
        return self.ibp.act_per_robot(self.ibp_genomes(genomes), owner, y)

    def extra_repr(self) -> str:
        return f"k={self.k}, n_instances={self.n_instances}, n_params={self.n_params}"
