"""``SonarEnv``: the simulator as a batched torchrl ``EnvBase`` (as torchrl's pendulum
tutorial declares specs, seeds and batches)."""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from embedrl.config import UserError
from embedrl.sim.arena import Arena
from embedrl.sim.physics import Physics
from embedrl.sim.sonar import cast_sonar, sensor_subset
from embedrl.sim.world import bumped, evaluation, move, random_free_poses


class SonarEnv(EnvBase):
    """A batch of sonar robots in one arena.

    Parameters
    ----------
    arena : str, Path or Arena
        A name from ``conf/arena/``, a YAML path, or a loaded arena.
    sensors : int
        Sonars per robot; must divide ``collect_sensors``.
    batch_size : sequence of one int
        ``[B]`` robots; robot ``b`` starts at ``arena.starts[b % 5]``.
    device : str or torch.device
    physics : Physics, optional
    random_starts : bool
        Start at random free poses (seeded with ``set_seed``) instead of the arena's.
    collect_sensors : int
        The collection robot's sonars (``collect.sensors``), whose readings an embedding of
        these robots' readings was fitted to: ``sensors`` are every k-th of them.

    Notes
    -----
    Keys: observation ``"sonar"`` [B, N] (readings / range, 1 = nothing seen) and
    ``"pose"`` [B, 3]; ``"action"`` [B, 1] in [0, 1]; ``"reward"`` [B, 1] is the
    episode's evaluation at its last step and 0 before; ``"truncated"`` is the time-out.
    A robot whose episode has ended is held where it stopped until it is reset.
    """

    batch_locked = True

    def __init__(self, arena="empty", sensors: int = 72, batch_size=(1,), device="cpu",
                 physics: Physics | None = None, random_starts: bool = False,
                 collect_sensors: int = 72):
        batch_size = torch.Size(batch_size)
        if len(batch_size) != 1 or batch_size[0] < 1:
            raise UserError(f"batch_size = {list(batch_size)}: expected one positive int, [B]")
        sensor_subset(sensors, collect_sensors)  # validates
        super().__init__(device=device, batch_size=batch_size)
        self.arena = (arena if isinstance(arena, Arena) else Arena.load(arena)).to(self.device)
        self.sensors = sensors
        self.physics = physics or Physics()
        self.random_starts = random_starts
        self._generator = torch.Generator().manual_seed(0)
        B, N = batch_size[0], sensors
        bool_spec = dict(n=2, shape=(B, 1), dtype=torch.bool, device=self.device)
        self.observation_spec = Composite(
            sonar=Bounded(0.0, 1.0, shape=(B, N), dtype=torch.float32, device=self.device),
            pose=Unbounded(shape=(B, 3), dtype=torch.float32, device=self.device),
            shape=batch_size,
        )
        self.action_spec = Bounded(0.0, 1.0, shape=(B, 1), dtype=torch.float32,
                                   device=self.device)
        self.reward_spec = Unbounded(shape=(B, 1), dtype=torch.float32, device=self.device)
        self.done_spec = Composite(done=Categorical(**bool_spec),
                                   terminated=Categorical(**bool_spec),
                                   truncated=Categorical(**bool_spec), shape=batch_size)
        self._pose = torch.zeros(B, 3, device=self.device)
        self._steps = torch.zeros(B, dtype=torch.int64, device=self.device)
        self._done = torch.ones(B, dtype=torch.bool, device=self.device)
        self._timed_out = torch.zeros(B, dtype=torch.bool, device=self.device)
        self._fires = torch.zeros(B, dtype=torch.bool, device=self.device)

    def _observe(self) -> dict:
        pose = self._pose
        sonar = cast_sonar(self.arena, pose[:, :2], pose[:, 2], self.sensors,
                           self.physics.radius, self.physics.max_range)
        # decided on metres, as run_episodes does, not on the rescaled observation
        self._fires = (sonar < self.physics.max_range).any(dim=1)
        return {"sonar": sonar / self.physics.max_range, "pose": pose.clone()}

    def _done_keys(self) -> dict:
        done = self._done[:, None].clone()
        truncated = self._timed_out[:, None].clone()
        return {"done": done, "terminated": done & ~truncated, "truncated": truncated}

    def _reset(self, tensordict: TensorDictBase | None, **kwargs) -> TensorDictBase:
        B = self.batch_size[0]
        mask = torch.ones(B, dtype=torch.bool, device=self.device)
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict["_reset"].reshape(B).to(self.device)
        idx = torch.nonzero(mask).squeeze(1)
        if self.random_starts:
            starts = random_free_poses(self.arena, idx.numel(), self._generator).to(self.device)
        else:
            starts = self.arena.starts[idx % self.arena.starts.shape[0]]
        self._pose[idx] = starts
        self._steps[idx] = 0
        self._done[idx] = False
        self._timed_out[idx] = False
        return TensorDict({**self._observe(), **self._done_keys()},
                          batch_size=self.batch_size, device=self.device)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        B = self.batch_size[0]
        running = ~self._done
        fires = self._fires & running
        action = tensordict["action"].reshape(B).to(self._pose.dtype).clamp(0.0, 1.0)
        moved = move(self._pose, action, fires, self.physics)
        self._pose = torch.where(running[:, None], moved, self._pose)
        self._steps = self._steps + running.long()
        hit = bumped(self.arena, self._pose[:, :2], self.physics.radius) & running
        goal = (self._pose[:, 0] <= self.arena.goal_x) & ~hit & running
        timeout = (self._steps >= self.physics.max_steps) & running & ~hit & ~goal
        ended = hit | goal | timeout
        reward = torch.where(ended, evaluation(goal, self._steps.clamp(min=1),
                                               self._pose[:, 0], self.arena.goal_x), 0.0)
        self._done = self._done | ended
        self._timed_out = self._timed_out | timeout
        return TensorDict({**self._observe(), "reward": reward[:, None], **self._done_keys()},
                          batch_size=self.batch_size, device=self.device)

    def _set_seed(self, seed: int | None):
        self._generator = torch.Generator().manual_seed(0 if seed is None else int(seed))
