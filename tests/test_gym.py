"""Gymnasium (embedrl.gym): Gymnasium's own env checker, the vector env on the batched
simulator with its autoreset, and episodes equal to SonarEnv's for the same actions."""

import gymnasium
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from tensordict import TensorDict

import embedrl.gym  # noqa: F401  (registers embedrl/Sonar-v0)
from embedrl.sim import Physics, SonarEnv


def test_gymnasiums_checker_passes():
    env = gymnasium.make("embedrl/Sonar-v0", arena="one_obstacle", sensors=6, max_steps=200)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (6,) and env.action_space.shape == (1,)


def _sonar_env_episodes(arena, sensors, actions, max_steps):
    """SonarEnv's own rollout of [T, B] actions: observation, reward, terminated and
    truncated at every step, [T, B, ...]."""
    env = SonarEnv(arena, sensors, batch_size=[actions.shape[1]],
                   physics=Physics(max_steps=max_steps))
    td = env.reset()
    obs, rew, term, trunc = [td["sonar"].numpy()], [], [], []
    for a in actions:
        out = env.step(TensorDict({"action": torch.as_tensor(a)[:, None]},
                                  batch_size=[actions.shape[1]]))["next"]
        obs.append(out["sonar"].numpy())
        rew.append(out["reward"][:, 0].numpy())
        term.append(out["terminated"][:, 0].numpy())
        trunc.append(out["truncated"][:, 0].numpy())
    return np.array(obs), np.array(rew), np.array(term), np.array(trunc)


def test_the_vector_env_steps_sonar_envs_episodes_and_resets_on_the_next_step():
    rng = np.random.default_rng(0)
    T, B = 700, 8
    actions = rng.random((T, B)).astype(np.float32)
    actions[:, :4] = 0.5                     # straight on: these reach the goal, in turn
    want_obs, want_rew, want_term, want_trunc = _sonar_env_episodes("empty", 12, actions, 600)
    envs = gymnasium.make_vec("embedrl/Sonar-v0", num_envs=B, arena="empty", sensors=12,
                              max_steps=600)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (B, 12) and obs.dtype == np.float32
    np.testing.assert_array_equal(obs, want_obs[0])
    ended = np.full(B, -1)                   # the step at which each robot's episode ended
    for t in range(T):
        obs, rew, term, trunc, _ = envs.step(actions[t][:, None])
        first = ended < 0
        np.testing.assert_array_equal(obs[first], want_obs[t + 1][first])
        np.testing.assert_allclose(rew[first], want_rew[t][first], rtol=0, atol=1e-7)
        np.testing.assert_array_equal(term[first], want_term[t][first])
        np.testing.assert_array_equal(trunc[first], want_trunc[t][first])
        restarted = (ended >= 0) & (ended == t - 1)   # ended on the last step: reset now
        if restarted.any():                  # back at its start, as at the first reset
            np.testing.assert_array_equal(obs[restarted], want_obs[0][restarted])
            assert not (term[restarted] | trunc[restarted]).any()
            assert (rew[restarted] == 0).all()
        ended[first & (term | trunc)] = t
    assert (ended >= 0).all()                # every robot's first episode ended
    assert want_term.any() and want_trunc.any()      # at the goal, and at the time-out
    assert len(set(ended.tolist())) > 3      # at different steps: resets out of step
    envs.close()


def test_the_single_env_cycles_the_starts_and_sums_to_the_episodes_evaluation():
    env = gymnasium.make("embedrl/Sonar-v0", arena="empty", sensors=6, max_steps=300)
    starts = []
    for _ in range(6):
        _, info = env.reset()
        starts.append(info["start"])
    assert starts == [0, 1, 2, 3, 4, 0]
    _, info = env.reset(seed=1)
    assert info["start"] == 0
    total, done = 0.0, False
    while not done:                          # straight ahead: "empty" has nothing in the way
        _, r, terminated, truncated, _ = env.step(np.array([0.5], np.float32))
        total += r
        done = terminated or truncated
    # the paper's reward is 0 until the last step, then the episode's evaluation: SonarEnv's
    want = _sonar_env_episodes("empty", 6, np.full((300, 1), 0.5, np.float32), 300)[1]
    assert total == pytest.approx(float(want.sum()), abs=1e-6)


def test_an_embedding_gives_its_images_and_progress_adds_the_metres():
    from embedrl.embedding import make_embedding
    readings = torch.rand(200, 6, generator=torch.Generator().manual_seed(0))
    emb = make_embedding("isomap", dim=2, n_neighbors=8).fit(readings)
    env = gymnasium.make("embedrl/Sonar-v0", arena="empty", sensors=6, embedding=emb, dim=2,
                         reward="progress", progress=0.1, max_steps=50)
    obs, _ = env.reset(seed=0)
    raw = gymnasium.make("embedrl/Sonar-v0", arena="empty", sensors=6, max_steps=50)
    raw_obs, _ = raw.reset(seed=0)
    np.testing.assert_allclose(obs, emb.transform(torch.as_tensor(raw_obs)[None])[0].numpy(),
                               atol=1e-6)
    assert obs.shape == (2,)
    x0 = env.unwrapped.robots.sim._pose[0, 0].item()
    _, r, *_ = env.step(np.array([0.5], np.float32))
    x1 = env.unwrapped.robots.sim._pose[0, 0].item()
    assert r == pytest.approx(0.1 * (x0 - x1), abs=1e-6)     # no episode ended: progress alone


@pytest.mark.parametrize("kwargs, message", [
    ({"reward": "dense"}, "reward = 'dense': expected one of paper, progress"),
    ({"progress": -1.0}, "progress = -1.0: expected a number >= 0"),
    ({"sensors": 5}, "sensors = 5"),
])
def test_bad_arguments_are_one_line(kwargs, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        gymnasium.make("embedrl/Sonar-v0", **kwargs)
    with pytest.raises(ValueError, match="num_envs = 0"):
        gymnasium.make_vec("embedrl/Sonar-v0", num_envs=0)
