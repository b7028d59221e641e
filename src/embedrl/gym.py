"""Gymnasium: the sonar robot as ``embedrl/Sonar-v0``, and its vector env on the batched
simulator (one ``SonarEnv`` of ``num_envs`` robots, not ``num_envs`` copies).

    import gymnasium
    import embedrl.gym   # registers embedrl/Sonar-v0 (or name it: "embedrl.gym:embedrl/Sonar-v0")
    env = gymnasium.make("embedrl/Sonar-v0", arena="one_obstacle", sensors=72,
                         embedding="isomap", dim=2)
    envs = gymnasium.make_vec("embedrl/Sonar-v0", num_envs=8, arena="two_obstacles")

Observation: the readings / range, a ``Box`` in [0, 1] of ``sensors`` floats, or with
``embedding`` (a name, fitted from the cache as ``python -m embedrl`` fits it, or a fitted
``Embedding``) their image, ``dim`` floats, bounded in [0, 1] where the translation cannot
leave the training images' box (``EmbedReadings``' rule), unbounded otherwise.  Action: the
turn, a ``Box`` [0, 1] of one float.  Reward: ``paper`` (the episode's evaluation at its
last step, 0 before: summed over an episode it is the episode's part of CMA-ES's fitness)
or ``progress`` (the same plus ``progress`` per metre gained towards the goal line, as
``rl.reward``).  ``terminated`` at the goal or a bump, ``truncated`` at the time-out
(``max_steps``, default SPEC's 10,000).  The single env starts episode k at the arena's
start k % 5 (``reset(seed=...)`` begins again at start 0; ``options={"start": i}`` picks
one); the vector env's robot i always starts at start i % 5, as ``SonarEnv``'s does, and
resets itself on the step after its episode ends (Gymnasium's ``NEXT_STEP`` autoreset).
"""

from __future__ import annotations

import dataclasses

import gymnasium
import numpy as np
import torch
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from tensordict import TensorDict

from embedrl.config import UserError
from embedrl.embedding.base import Embedding
from embedrl.envs import EmbedReadings, embedding_is_bounded
from embedrl.sim.env import SonarEnv
from embedrl.sim.physics import Physics

ID = "embedrl/Sonar-v0"
REWARDS = ("paper", "progress")


class Robots:
    """``num_envs`` robots of one ``SonarEnv``, stepped with numpy actions: what the single
    and the vector env share.  Observations [num_envs, width] float32."""

    def __init__(self, arena="empty", sensors: int = 72, embedding=None, dim: int = 2,
                 reward: str = "paper", progress: float = 0.1, max_steps: int | None = None,
                 num_envs: int = 1, device: str = "cpu", physics: Physics | None = None,
                 collect_sensors: int = 72):
        if reward not in REWARDS:
            raise UserError(f"reward = {reward!r}: expected one of {', '.join(REWARDS)}")
        if not progress >= 0:
            raise UserError(f"progress = {progress!r}: expected a number >= 0 (reward per metre)")
        physics = physics or Physics()       # a run's own (python -m embedrl.rl), or SPEC's
        if max_steps is not None:
            physics = dataclasses.replace(physics, max_steps=int(max_steps))
        self.sim = SonarEnv(arena, sensors, batch_size=[num_envs], device=device,
                            physics=physics, collect_sensors=collect_sensors)
        self.embedding = _embedding(embedding, sensors, dim, collect_sensors)
        self.reward, self.progress, self.num_envs = reward, float(progress), num_envs
        width = sensors if self.embedding is None else self.embedding.dim
        bounded = self.embedding is None or embedding_is_bounded(self.embedding)
        low, high = (0.0, 1.0) if bounded else (-np.inf, np.inf)
        self.observation_space = spaces.Box(low, high, shape=(width,), dtype=np.float32)
        self.action_space = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
        self._x = np.zeros(num_envs)

    def _observation(self, td) -> np.ndarray:
        sonar = td["sonar"]
        if self.embedding is not None:
            sonar = self.embedding.transform(sonar)
        return sonar.detach().cpu().numpy().astype(np.float32)

    def reset(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Robots in ``mask`` (all by default) back to their starts; every robot's
        observation."""
        mask = np.ones(self.num_envs, bool) if mask is None else np.asarray(mask, bool)
        # SonarEnv's own reset, which observes every robot: torchrl's public reset fills the
        # robots it did not reset with zeros
        td = self.sim._reset(TensorDict({"_reset": torch.as_tensor(mask)[:, None]},
                                        batch_size=self.sim.batch_size))
        self._x = td["pose"][:, 0].cpu().numpy().astype(np.float64)
        return self._observation(td)

    def place(self, index: int, pose) -> None:
        """Robot ``index`` at ``pose`` (x, y, heading) instead of its start (before a step)."""
        self.sim._pose[index] = torch.as_tensor(pose, dtype=self.sim._pose.dtype)
        self._x[index] = float(pose[0])

    def observe(self) -> np.ndarray:
        return self._observation(TensorDict(self.sim._observe(), batch_size=self.sim.batch_size))

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Observation, reward, terminated, truncated of every robot ([num_envs] each but
        the first); a robot whose episode has ended is held and gets 0."""
        action = torch.as_tensor(np.asarray(actions, np.float32).reshape(self.num_envs, 1))
        out = self.sim.step(TensorDict({"action": action}, batch_size=self.sim.batch_size))
        nxt = out["next"]
        reward = nxt["reward"][:, 0].cpu().numpy().astype(np.float64)
        x = nxt["pose"][:, 0].cpu().numpy().astype(np.float64)
        if self.reward == "progress":
            reward = reward + self.progress * (self._x - x)
        self._x = x
        return (self._observation(nxt), reward, nxt["terminated"][:, 0].cpu().numpy(),
                nxt["truncated"][:, 0].cpu().numpy())


def _embedding(embedding, sensors: int, dim: int, collect_sensors: int) -> Embedding | None:
    if embedding is None or isinstance(embedding, Embedding):
        if isinstance(embedding, Embedding) and getattr(embedding, "Y_", None) is None:
            raise UserError("embedding: a fitted Embedding is needed "
                             "(make_embedding(name, dim=...).fit(readings)), or its name")
        return embedding
    return EmbedReadings.from_cache(str(embedding), sensors=sensors, dim=dim,
                                    overrides=[f"collect.sensors={collect_sensors}"]).embedding


class SonarGymEnv(gymnasium.Env):
    """One robot (``Robots`` of one): see the module's docstring for the spaces."""

    metadata = {"render_modes": []}

    def __init__(self, **kwargs):
        self.robots = Robots(num_envs=1, **kwargs)
        self.observation_space = self.robots.observation_space
        self.action_space = self.robots.action_space
        self._episode = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """The next episode's first observation and ``{"start": i}``: start k % 5 for the
        k-th episode since ``seed`` (``options={"start": i}`` picks one)."""
        super().reset(seed=seed)
        if seed is not None:
            self._episode = 0
        starts = self.robots.sim.arena.starts
        start = (options or {}).get("start", self._episode % starts.shape[0])
        if not 0 <= int(start) < starts.shape[0]:
            raise UserError(f"start = {start!r}: expected 0 to {starts.shape[0] - 1}")
        self._episode += 1
        self.robots.reset()
        self.robots.place(0, starts[int(start)].cpu())
        return self.robots.observe()[0], {"start": int(start)}

    def step(self, action):
        """Gymnasium's five: observation, reward, terminated (goal or bump), truncated
        (time-out), an empty info."""
        obs, reward, terminated, truncated = self.robots.step(np.asarray(action)[None])
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), {}


class SonarVectorEnv(VectorEnv):
    """``num_envs`` robots in one batched simulator; robot i starts at the arena's start
    i % 5; an ended episode is reset on the next step (``NEXT_STEP``), whose reward is 0."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, **kwargs):
        if not isinstance(num_envs, int) or num_envs < 1:
            raise UserError(f"num_envs = {num_envs!r}: expected an integer >= 1")
        self.robots = Robots(num_envs=num_envs, **kwargs)
        self.num_envs = num_envs
        self.single_observation_space = self.robots.observation_space
        self.single_action_space = self.robots.action_space
        self.observation_space = gymnasium.vector.utils.batch_space(
            self.single_observation_space, num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space,
                                                               num_envs)
        self._ended = np.zeros(num_envs, bool)

    def reset(self, *, seed=None, options=None):
        """Every robot at its start: observations [num_envs, width], an empty info."""
        super().reset(seed=seed)
        self._ended[:] = False
        return self.robots.reset(), {}

    def step(self, actions):
        """Actions [num_envs, 1]: Gymnasium's five, batched; a robot whose episode ended on
        the last step is reset in this one (reward 0, neither terminated nor truncated)."""
        ended = self._ended.copy()
        obs, reward, terminated, truncated = self.robots.step(actions)   # the ended are held
        if ended.any():
            obs = self.robots.reset(ended)
            reward[ended], terminated[ended], truncated[ended] = 0.0, False, False
        self._ended = terminated | truncated
        return obs, reward, terminated, truncated, {}


gymnasium.register(id=ID, entry_point="embedrl.gym:SonarGymEnv",
                   vector_entry_point="embedrl.gym:SonarVectorEnv")
