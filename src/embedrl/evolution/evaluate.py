"""One fitness evaluation = five examinations from the arena's start poses, summed (paper V-C).

Every genome of every run is evaluated in ONE simulator batch: robot ``b`` carries genome
``b // S`` from start pose ``b % S`` (S = 5 starts).  The embedding's translation and the
policy run only for robots whose sensors fire; the others go straight and need neither.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from embedrl.embedding import Embedding
from embedrl.policy import IBP
from embedrl.sim import Arena, Episodes, Physics, run_episodes


@dataclass
class Evaluation:
    fitness: torch.Tensor     # [G] sum of the five evaluations (float64)
    reached: torch.Tensor     # [G, S] bool
    episodes: Episodes        # per robot, [G * S]


def evaluate(genomes: torch.Tensor, arena: Arena, sensors: int, embedding: Embedding,
             policy: IBP, physics: Physics, record: bool = False) -> Evaluation:
    """Fitness of ``genomes`` [G, n_params] (on the simulation's device)."""
    starts = arena.starts.to(genomes.device)
    S = starts.shape[0]
    G = genomes.shape[0]
    robot_starts = starts.repeat(G, 1)
    owner = torch.arange(G * S, device=genomes.device) // S

    def act(robots: torch.Tensor, sonar: torch.Tensor) -> torch.Tensor:
        return policy.act_per_robot(genomes, owner[robots], embedding.transform(sonar))

    episodes = run_episodes(arena, sensors, robot_starts, act, physics, record=record)
    fitness = episodes.reward.double().view(G, S).sum(dim=1)
    return Evaluation(fitness.cpu(), episodes.reached.view(G, S).cpu(), episodes)
