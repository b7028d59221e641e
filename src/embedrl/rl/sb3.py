"""Stable-Baselines3's PPO on the sonar robots (``python -m embedrl.rl rl=sb3``): the proof
that embedrl's Gymnasium vector env serves an RL library as it comes.

SB3 takes its own ``VecEnv``, which resets an ended episode within the step that ended it
(the last observation in ``info["terminal_observation"]``); Gymnasium's vector env resets on
the next step. ``SB3VecEnv`` drives the robots of a ``SonarVectorEnv`` (one batched
simulator, ``gymnasium.make_vec("embedrl/Sonar-v0", num_envs=N, ...)``) by SB3's rule.

``SB3Trainer`` has the face of ``rl.ppo.Trainer`` (``collector``, ``update``, the counters,
``state_dict``), so ``python -m embedrl.rl`` writes the same ``metrics.csv``; its
hyper-parameters are ``rl``'s, mapped onto SB3's names (``n_steps`` = frames_per_batch /
envs). Its deterministic policy (the Gaussian's mean, clipped to [0, 1] as SB3's
``predict`` clips) is measured as CMA-ES's fitness is, by ``rl.ppo.fitness_of``.
"""

from __future__ import annotations

import io

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from embedrl.gym import SonarVectorEnv


class SB3VecEnv(VecEnv):
    """SB3's ``VecEnv`` over a ``SonarVectorEnv``'s robots; ``episodes`` counts ended ones."""

    def __init__(self, vector_env: SonarVectorEnv):
        self.robots = vector_env.robots
        self.render_mode = None             # SB3 asks for it; the robots draw nothing
        super().__init__(vector_env.num_envs, vector_env.single_observation_space,
                         vector_env.single_action_space)
        self.episodes = 0
        self._actions = None

    def reset(self) -> np.ndarray:
        """Every robot at its start: observations [num_envs, width]."""
        return self.robots.reset()

    def step_async(self, actions: np.ndarray) -> None:
        """Keep ``actions`` [num_envs, 1] for ``step_wait`` (the robots step in one batch)."""
        self._actions = actions

    def step_wait(self):
        """SB3's four: observations, rewards, dones and infos; an ended robot is reset at
        once, its last observation in ``info["terminal_observation"]``."""
        obs, reward, terminated, truncated = self.robots.step(self._actions)
        done = terminated | truncated
        infos = [{} for _ in range(self.num_envs)]
        if done.any():
            for i in np.flatnonzero(done):
                # SB3 bootstraps the value of a truncated episode from its last observation
                infos[i] = {"terminal_observation": obs[i],
                            "TimeLimit.truncated": bool(truncated[i] and not terminated[i])}
            obs = self.robots.reset(done)
            self.episodes += int(done.sum())
        return obs, reward.astype(np.float32), done, infos

    def close(self) -> None:
        """Nothing to release: the robots are tensors of this process."""
        pass

    def get_attr(self, attr_name, indices=None):
        """The attribute of this vec env, once an index (the robots share it)."""
        return [getattr(self, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name, value, indices=None) -> None:
        """Set the attribute of this vec env (for every robot)."""
        setattr(self, attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        """Not served: there are no sub-envs to call."""
        raise NotImplementedError("SB3VecEnv: its robots are one simulator, not envs to call")

    def env_is_wrapped(self, wrapper_class, indices=None):
        """False for every index: no Gymnasium wrapper sits between SB3 and the robots."""
        return [False] * len(self._get_indices(indices))


class SB3Agent:
    """``rl.ppo.fitness_of``'s face: the deterministic turn [A] of observations [A, n].

    The Gaussian's mean through the policy's own layers, clipped to [0, 1]: what SB3's
    ``predict(obs, deterministic=True)`` returns (tests/test_sb3.py holds them equal), without
    its numpy round trip and checks, 1.4 ms a call (a measurement of a policy that circles
    makes 10,000)."""

    def __init__(self, model: PPO):
        self.model = model

    def act(self, observation: torch.Tensor) -> torch.Tensor:
        policy = self.model.policy
        with torch.no_grad():
            features = policy.extract_features(observation.to(torch.float32),
                                               policy.pi_features_extractor)
            mean = policy.action_net(policy.mlp_extractor.forward_actor(features))
        return mean.clamp(0.0, 1.0).reshape(-1)


class SB3Trainer:
    """SB3's PPO, one ``learn`` call of one rollout per update."""

    def __init__(self, env: SB3VecEnv, rl, seed: int):
        self.env, self.rl = env, rl
        self.rollout = int(rl.frames_per_batch) // int(rl.envs)
        self.model = PPO(
            "MlpPolicy", env, n_steps=self.rollout, batch_size=int(rl.minibatch),
            n_epochs=int(rl.epochs), learning_rate=float(rl.lr), gamma=float(rl.gamma),
            gae_lambda=float(rl.lmbda), clip_range=float(rl.clip), ent_coef=float(rl.entropy),
            vf_coef=1.0, max_grad_norm=float(rl.max_grad_norm), seed=seed, device="cpu",
            policy_kwargs={"net_arch": [int(rl.hidden)] * 2, "activation_fn": torch.nn.Tanh})
        _quiet(self.model)
        self.agent = SB3Agent(self.model)
        self.updates = 0

    @property
    def frames(self) -> int:
        return int(self.model.num_timesteps)

    @property
    def episodes(self) -> int:
        return self.env.episodes

    def collector(self, updates_left: int):
        """What ``python -m embedrl.rl`` loops over: one item an update left."""
        return range(updates_left)          # SB3 collects inside learn()

    def update(self, _batch=None) -> dict:
        """One rollout of ``rl.frames_per_batch`` robot-steps and SB3's PPO update on it;
        ``{"scale": the policy's mean standard deviation}``."""
        self.model.learn(total_timesteps=self.rollout * self.env.num_envs,
                         reset_num_timesteps=False, progress_bar=False)
        self.updates += 1
        scale = float(torch.exp(self.model.policy.log_std.detach()).mean())
        return {"scale": scale}

    def state_dict(self) -> dict:
        """The model (SB3's own zip: policy and optimizer), the counters, torch's generator."""
        buf = io.BytesIO()
        self.model.save(buf)
        return {"model": buf.getvalue(), "updates": self.updates, "frames": self.frames,
                "episodes": self.episodes, "torch_rng": torch.get_rng_state()}

    def load_state_dict(self, state: dict) -> None:
        """Back to ``state_dict()``'s state (the episodes in flight then are not kept)."""
        self.model = PPO.load(io.BytesIO(state["model"]), env=self.env, device="cpu")
        _quiet(self.model)                  # SB3 saves no logger: set it again
        self.agent = SB3Agent(self.model)
        self.updates, self.env.episodes = state["updates"], state["episodes"]
        torch.set_rng_state(state["torch_rng"])


def _quiet(model) -> None:
    """A logger that writes nowhere: without one, each ``learn`` call (one an update here)
    makes SB3 configure its own, which creates an empty SB3-<time> folder in the system's
    temporary folder (thousands in a run). The run's numbers go to its metrics.csv."""
    # lazy: stable_baselines3 comes with the sb3 extra
    from stable_baselines3.common.logger import Logger
    model.set_logger(Logger(folder=None, output_formats=[]))
