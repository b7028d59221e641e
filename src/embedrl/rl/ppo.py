"""PPO on the sonar robots, from torchrl's own parts, top to bottom.

The robot sees what the evolution app's robots see: the readings of ``sensors`` sonars, raw
(``embedding=identity``: PPO.IBP.72) or through a fitted embedding (``EmbedReadings``:
PPO.Isomap.72.2).  A small actor-critic (two tanh layers each) outputs a TanhNormal turn
in [0, 1]; ``rl.envs`` robots collect ``rl.frames_per_batch`` frames a batch from the
arena's five starts (robot b from start b % 5); GAE and ``ClipPPOLoss`` update it
``rl.epochs`` times in minibatches.  Every ``rl.eval_every`` updates the deterministic
policy (the TanhNormal's deterministic sample: its loc through the tanh and onto [0, 1]) is
measured exactly as CMA-ES's fitness is: one episode from each of the five starts on the
simulator, summed (``sim.run_episodes``).

Rewards (``rl.reward``): ``paper``, the episode's evaluation at its last step (0.1 + 1/T
at the goal, -distance / T otherwise: sparse); ``progress``, the same plus
``rl.progress`` times the metres a step brings the robot towards the goal line (dense).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.transforms import Transform
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.modules import ProbabilisticActor, TanhNormal, ValueOperator
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from embedrl.envs import EmbedReadings, SonarEnv
from embedrl.sim import Arena, Physics, run_episodes


class ProgressReward(Transform):
    """Adds ``coef`` times the metres a step moved the robot towards the goal line."""

    def __init__(self, coef: float):
        super().__init__(in_keys=["pose"], out_keys=["reward"])
        self.coef = coef

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase):
        gained = tensordict["pose"][..., 0] - next_tensordict["pose"][..., 0]
        next_tensordict["reward"] = next_tensordict["reward"] + self.coef * gained[..., None]
        return next_tensordict

    def _reset(self, tensordict, tensordict_reset):
        return tensordict_reset


@dataclass
class Agent:
    actor: ProbabilisticActor
    critic: ValueOperator
    obs_key: str
    _transforms: list | None = field(default=None, init=False, repr=False)

    def act(self, observation: torch.Tensor) -> torch.Tensor:
        """The deterministic action [A] of observations [A, n]: the TanhNormal's deterministic
        sample, its transforms (tanh, then the affine map onto [0, 1]) applied to the loc.

        The actor itself gives the same numbers (tests/test_rl.py holds them equal), but it
        builds a TensorDict and a distribution at every call: 4 to 6 ms a call against 0.8,
        and a measurement of a policy that never reaches the goal takes 10,000 calls.  The
        transforms do not depend on the observation; they are taken from the actor once."""
        with torch.no_grad():
            if self._transforms is None:
                with set_exploration_type(ExplorationType.DETERMINISTIC):
                    self._transforms = list(self.actor.get_dist(TensorDict(
                        {self.obs_key: observation[:1]}, batch_size=[1])).transforms)
            loc, _ = self.actor.module[0].module(observation)
            for transform in self._transforms:
                loc = transform(loc)
        return loc.reshape(-1)


def make_env(arena: Arena, sensors: int, envs: int, physics: Physics, embedding, reward: str,
             progress: float, device, collect_sensors: int = 72) -> tuple[TransformedEnv, str]:
    transforms = []
    obs_key = "sonar"
    if embedding is not None:
        transforms.append(EmbedReadings(embedding))
        obs_key = "embedded"
    if reward == "progress":
        transforms.append(ProgressReward(progress))
    env = TransformedEnv(SonarEnv(arena, sensors=sensors, batch_size=[envs], device=device,
                                  physics=physics, collect_sensors=collect_sensors),
                         Compose(*transforms))
    return env, obs_key


def make_agent(env: TransformedEnv, obs_key: str, hidden: int) -> Agent:
    width = env.observation_spec[obs_key].shape[-1]

    def mlp(out):
        return nn.Sequential(nn.Linear(width, hidden), nn.Tanh(), nn.Linear(hidden, hidden),
                             nn.Tanh(), nn.Linear(hidden, out))

    policy = TensorDictModule(nn.Sequential(mlp(2), NormalParamExtractor()),
                              in_keys=[obs_key], out_keys=["loc", "scale"])
    actor = ProbabilisticActor(policy, in_keys=["loc", "scale"], spec=env.action_spec,
                               distribution_class=TanhNormal,
                               distribution_kwargs={"low": 0.0, "high": 1.0},
                               return_log_prob=True)
    critic = ValueOperator(mlp(1), in_keys=[obs_key])
    return Agent(actor, critic, obs_key)


def fitness_of(agent: Agent, arena: Arena, sensors: int, physics: Physics, embedding):
    """(fitness: the five starts' evaluations summed, goals reached of 5, robot-steps) of
    the deterministic policy: CMA-ES's fitness, on the reference loop."""
    def act(robots, sonar):
        y = sonar if embedding is None else embedding.transform(sonar)
        return agent.act(y.to(torch.float32))

    episodes = run_episodes(arena.starts.clone(), act, arena=arena, n_sensors=sensors,
                            physics=physics)
    return float(episodes.reward.double().sum()), int(episodes.reached.sum()), \
        int(episodes.robot_steps)


class Trainer:
    """The PPO loop; ``state_dict``/``load_state_dict`` make it resumable between updates."""

    def __init__(self, env, agent: Agent, rl):
        self.env, self.agent, self.rl = env, agent, rl
        self.advantage = GAE(gamma=float(rl.gamma), lmbda=float(rl.lmbda),
                             value_network=agent.critic, average_gae=True)
        self.loss = ClipPPOLoss(agent.actor, agent.critic, clip_epsilon=float(rl.clip),
                                entropy_coeff=float(rl.entropy), critic_coeff=1.0,
                                loss_critic_type="smooth_l1", normalize_advantage=True)
        self.optim = torch.optim.Adam(self.loss.parameters(), lr=float(rl.lr))
        self.buffer = ReplayBuffer(storage=LazyTensorStorage(int(rl.frames_per_batch)),
                                   sampler=SamplerWithoutReplacement(),
                                   batch_size=int(rl.minibatch))
        self.updates = 0
        self.frames = 0
        self.episodes = 0

    def collector(self, updates_left: int) -> Collector:
        return Collector(self.env, self.agent.actor,
                         frames_per_batch=int(self.rl.frames_per_batch),
                         total_frames=updates_left * int(self.rl.frames_per_batch))

    def update(self, data: TensorDictBase) -> dict:
        """One PPO update on a collected batch [envs, T]."""
        self.frames += data.numel()
        self.episodes += int(data["next", "done"].sum())
        losses = []
        for _ in range(int(self.rl.epochs)):
            with torch.no_grad():
                self.advantage(data)
            self.buffer.extend(data.reshape(-1))
            for _ in range(max(1, data.numel() // int(self.rl.minibatch))):
                out = self.loss(self.buffer.sample())
                total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
                self.optim.zero_grad()
                total.backward()
                nn.utils.clip_grad_norm_(self.loss.parameters(), float(self.rl.max_grad_norm))
                self.optim.step()
                losses.append(float(total.detach()))
        self.updates += 1
        scale = float(data["scale"].mean()) if "scale" in data.keys() else math.nan
        return {"loss": sum(losses) / len(losses), "scale": scale}

    def state_dict(self) -> dict:
        return {"actor": self.agent.actor.state_dict(), "critic": self.agent.critic.state_dict(),
                "optim": self.optim.state_dict(), "updates": self.updates,
                "frames": self.frames, "episodes": self.episodes,
                "torch_rng": torch.get_rng_state()}

    def load_state_dict(self, state: dict) -> None:
        self.agent.actor.load_state_dict(state["actor"])
        self.agent.critic.load_state_dict(state["critic"])
        self.optim.load_state_dict(state["optim"])
        self.updates, self.frames, self.episodes = (state["updates"], state["frames"],
                                                    state["episodes"])
        torch.set_rng_state(state["torch_rng"])
