"""Stable-Baselines3's PPO on embedrl's Gymnasium vector env (rl/sb3.py, rl=sb3): SB3's own
VecEnv checks, its autoreset rule against the batched simulator, its deterministic action,
and python -m embedrl.rl rl=sb3 as a run that writes, repeats and resumes."""

import numpy as np
import pytest
import torch

pytest.importorskip("stable_baselines3")

from test_rl import QUICK, rl, rows  # noqa: E402

from embedrl.gym import SonarVectorEnv  # noqa: E402
from embedrl.rl.sb3 import SB3Trainer, SB3VecEnv  # noqa: E402


def test_the_vec_env_resets_an_ended_robot_within_its_step():
    """Straight on in an empty arena, robots at starts 0..4 reach the goal line or a wall at
    their own step: that step's observation is already the start's, the last one is in the
    info, and only the robots that ended were reset."""
    vec = SB3VecEnv(SonarVectorEnv(num_envs=5, arena="empty", sensors=6, max_steps=800))
    first = vec.reset()
    ended = np.zeros(5, bool)
    for _ in range(800):
        vec.step_async(np.full((5, 1), 0.5, np.float32))
        obs, reward, done, infos = vec.step_wait()
        for i in np.flatnonzero(done):
            assert "terminal_observation" in infos[i] and not infos[i]["TimeLimit.truncated"]
            assert reward[i] != 0                      # the episode's evaluation, at its end
            np.testing.assert_array_equal(obs[i], first[i])        # back at its start
            assert not np.array_equal(infos[i]["terminal_observation"], first[i])
        assert (reward[~done] == 0).all()                          # the paper's reward: sparse
        ended |= done
        if ended.all():
            break
    assert ended.all() and vec.episodes >= 5


def test_sb3s_own_env_checker_passes():
    from stable_baselines3.common.env_checker import check_env

    from embedrl.gym import SonarGymEnv
    check_env(SonarGymEnv(arena="one_obstacle", sensors=6, max_steps=100), warn=False)


def test_the_quick_deterministic_action_is_predicts():
    from omegaconf import OmegaConf

    from embedrl.paths import conf_dir
    settings = OmegaConf.load(conf_dir() / "rl" / "default.yaml")
    settings.envs, settings.frames_per_batch, settings.minibatch = 4, 64, 64
    trainer = SB3Trainer(SB3VecEnv(SonarVectorEnv(num_envs=4, arena="empty", sensors=6)),
                         settings, seed=0)
    with torch.no_grad():   # means across [0, 1] and beyond it: the clip is tested too
        trainer.model.policy.action_net.bias.fill_(0.5)
        trainer.model.policy.action_net.weight.normal_(
            0.0, 3.0, generator=torch.Generator().manual_seed(0))
    obs = torch.rand(200, 6)
    want = trainer.model.predict(obs.numpy(), deterministic=True)[0].reshape(-1)
    got = trainer.agent.act(obs).numpy()
    assert ((want > 0) & (want < 1)).any() and (want == 0).any() and (want == 1).any()
    np.testing.assert_array_equal(got, want)


def test_an_sb3_run_writes_evolution_style_rows_and_is_named_apart(tmp_path):
    """Through the command, as a user runs it (its same-seed bytes: tests/test_rl.py)."""
    r = rl(*QUICK, "rl=sb3", "runs=1", f"hydra.run.dir={tmp_path / 'a'}")
    assert r.returncode == 0, r.stderr[-2000:]
    table = rows(tmp_path / "a")
    assert [(t["run"], t["generation"], t["robot_steps"]) for t in table] == [
        ("0", "2", "512"), ("0", "4", "1024")]
    assert "SB3PPO.IBP.6" in r.stdout + r.stderr


def test_an_sb3_update_and_a_resumed_one_leave_no_folder_in_the_temporary_folder(
        tmp_path, monkeypatch):
    import tempfile

    from omegaconf import OmegaConf

    from embedrl.paths import conf_dir
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where SB3 would make SB3-<time>
    monkeypatch.delenv("SB3_LOGDIR", raising=False)
    settings = OmegaConf.load(conf_dir() / "rl" / "default.yaml")
    settings.envs, settings.frames_per_batch, settings.minibatch = 4, 64, 64
    trainer = SB3Trainer(SB3VecEnv(SonarVectorEnv(num_envs=4, arena="empty", sensors=6)),
                         settings, seed=0)
    trainer.update()
    trainer.load_state_dict(trainer.state_dict())
    trainer.update()
    assert trainer.frames == 128 and list(tmp_path.iterdir()) == []


def test_sb3s_ppo_learns_a_few_thousand_steps_on_embedded_inputs():
    """As a user would: make_vec with a fitted embedding, SB3's PPO for 4,096 steps, then its
    deterministic policy measured as CMA-ES's fitness is."""
    import gymnasium
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger

    from embedrl.envs import EmbedReadings
    from embedrl.rl.ppo import fitness_of
    from embedrl.rl.sb3 import SB3Agent
    from embedrl.sim import Arena, Physics
    embedding = EmbedReadings.from_cache("isomap", sensors=6, dim=2, overrides=[
        "collect.pool=3000", "collect.n_d=300"]).embedding
    envs = gymnasium.make_vec("embedrl/Sonar-v0", num_envs=8, arena="one_obstacle", sensors=6,
                              embedding=embedding, reward="progress", max_steps=200)
    assert envs.single_observation_space.shape == (2,)
    vec = SB3VecEnv(envs.unwrapped)
    model = PPO("MlpPolicy", vec, n_steps=128, batch_size=256, n_epochs=2, seed=0,
                device="cpu")
    model.set_logger(Logger(folder=None, output_formats=[]))  # no SB3-<time> folder in /tmp
    model.learn(4096)
    assert model.num_timesteps == 4096 and vec.episodes >= 8    # 200-step episodes ended
    fitness, goals, steps = fitness_of(SB3Agent(model), Arena.load("one_obstacle"), 6,
                                       Physics(max_steps=200), embedding)
    assert np.isfinite(fitness) and 0 <= goals <= 5 and 5 <= steps <= 5 * 200
