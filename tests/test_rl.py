"""python -m embedrl.rl: PPO from torchrl's parts, written like an evolution run."""

import csv
import os
import signal
import subprocess
import sys
import time

import pytest

QUICK = ["arena=empty", "embedding=identity", "sensors=6", "runs=2", "sim.max_steps=150",
         "collect.pool=3000", "collect.n_d=400", "rl.updates=4", "rl.eval_every=2",
         "rl.frames_per_batch=256", "rl.envs=16", "rl.minibatch=128", "rl.epochs=1"]


def rl(*args, timeout=600, **kw):
    return subprocess.run([sys.executable, "-m", "embedrl.rl", *args], capture_output=True,
                          text=True, timeout=timeout, **kw)


@pytest.fixture
def rl_here(command_here):
    """``rl`` in this process (conftest.py's ``command_here``; the killed run below, and
    tests/test_sb3.py's run, are processes)."""
    from embedrl.rl.__main__ import cli
    return lambda *args: command_here(cli, args)


def rows(folder):
    return list(csv.DictReader(open(folder / "metrics.csv")))


def test_a_ppo_run_writes_evolution_style_metrics(tmp_path, rl_here):
    r = rl_here(*QUICK, "embedding=isomap", "dim=2", f"hydra.run.dir={tmp_path / 'r'}")
    assert r.returncode == 0, r.stderr[-2000:]
    table = rows(tmp_path / "r")
    assert list(table[0]) == ["run", "generation", "evaluations", "best", "mean", "worst",
                              "best_so_far", "sigma", "successes", "robot_steps"]
    assert [(t["run"], t["generation"]) for t in table] == [("0", "2"), ("0", "4"),
                                                             ("1", "2"), ("1", "4")]
    for t in table:
        assert float(t["best"]) <= float(t["best_so_far"]) <= 0.5 + 5 * 1.0 / 1
        assert int(t["robot_steps"]) in (512, 1024) and 0 <= int(t["successes"]) <= 5
        assert float(t["evaluations"]) * 5 == int(float(t["evaluations"]) * 5)   # episodes
    from embedrl.runs import find_jobs
    job, = find_jobs(tmp_path)             # the report reads it as a condition of its own
    assert (job.method, job.family, job.sensors, job.dim, job.status) == (
        "PPO.Isomap.6.2", "PPO.Isomap", 6, 2, "finished")


def test_the_quick_deterministic_action_is_the_actors_own():
    """Agent.act skips the actor's TensorDict and distribution; the actor through torchrl,
    in its deterministic mode, is the reference, on inputs that saturate the tanh too."""
    import torch
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from embedrl.config import compose
    from embedrl.rl.ppo import make_agent, make_env
    from embedrl.sim import Arena, Physics
    cfg = compose(["arena=empty"])
    env, key = make_env(Arena.from_config(cfg.arena), 6, 4, Physics(), None, "paper", 0.0,
                        "cpu")
    torch.manual_seed(3)
    agent = make_agent(env, key, 16)
    with torch.no_grad():
        agent.actor.module[0].module[0][-1].weight.mul_(40)     # locs far into the tails
    for scale in (0.1, 1.0, 10.0, 1000.0):
        x = torch.randn(2000, 6) * scale
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            want = agent.actor(TensorDict({key: x}, batch_size=[2000]))["action"].reshape(-1)
        got = agent.act(x)
        assert torch.equal(got, want) and 0 <= float(got.min()) <= float(got.max()) <= 1


def train_here(overrides, folder):
    """``python -m embedrl.rl OVERRIDES`` into ``folder``, in this process: what the app's
    task function runs (a process spends most of its time importing torchrl, and SB3)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import open_dict

    from embedrl.paths import conf_dir
    from embedrl.rl.run import train
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        cfg = compose(config_name="ppo", overrides=list(overrides), return_hydra_config=True)
    HydraConfig.instance().set_config(cfg)
    with open_dict(cfg):
        del cfg["hydra"]                 # as the task function gets it
    return train(cfg, folder)


@pytest.mark.parametrize("library", [[], ["rl=sb3"]], ids=["torchrl", "sb3"])
def test_same_seed_same_numbers(tmp_path, library):
    if library:
        pytest.importorskip("stable_baselines3")
    train_here([*QUICK, *library, "runs=1"], tmp_path / "a")
    train_here([*QUICK, *library, "runs=1"], tmp_path / "b")
    assert (tmp_path / "a/metrics.csv").read_bytes() == (tmp_path / "b/metrics.csv").read_bytes()
    assert len(rows(tmp_path / "a")) == 2                  # measured at updates 2 and 4


@pytest.mark.parametrize("library", [[], ["rl=sb3"]], ids=["torchrl", "sb3"])
def test_a_killed_run_resumes_and_keeps_its_rows(tmp_path, library, rl_here):
    if library:
        pytest.importorskip("stable_baselines3")
    args = [*QUICK, *library, "rl.updates=8", f"hydra.run.dir={tmp_path / 'r'}"]
    proc = subprocess.Popen([sys.executable, "-m", "embedrl.rl", *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    metrics = tmp_path / "r/metrics.csv"
    deadline = time.time() + 300
    while time.time() < deadline and (not metrics.is_file() or len(rows(tmp_path / "r")) < 2):
        time.sleep(0.1)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    before = rows(tmp_path / "r")
    assert 2 <= len(before) < 8
    again = rl_here(*args)                               # started again in this process
    assert again.returncode == 0, again.stderr[-2000:]
    after = rows(tmp_path / "r")
    assert after[:len(before)] == before and len(after) == 8      # 2 runs x 4 measurements
    assert [int(t["generation"]) for t in after] == [2, 4, 6, 8] * 2


@pytest.mark.parametrize("override, message", [
    ("rl.updates=0", "rl.updates = 0: expected an integer >= 1"),
    ("rl.lr=-1", "rl.lr = -1: expected a number > 0"),
    ("rl.gamma=1.5", "rl.gamma = 1.5: expected a number in (0, 1]"),
    ("rl.reward=fun", "rl.reward = 'fun': expected one of paper, progress"),
    ("rl.frames_per_batch=8", "rl.frames_per_batch = 8: expected an integer >= rl.envs = 16"),
    ("sensors=5", "sensors = 5: expected a divisor of 72"),
    ("rl.library=jax", "rl.library = 'jax': expected one of torchrl, sb3"),
    ("rl=sb3 rl.frames_per_batch=250", "rl.frames_per_batch = 250: with rl=sb3 expected a "
                                       "multiple of rl.envs = 16"),
])
def test_bad_rl_values_are_refused(override, message):
    # the checks train() makes before it writes anything, in-process (a process each
    # spends 7 s importing torchrl); the next test runs one as a user does
    import re

    from hydra import compose, initialize_config_dir
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import open_dict

    from embedrl.config import UserError, embedding_name
    from embedrl.evolution.validate import validate
    from embedrl.paths import conf_dir
    from embedrl.rl.validate import validate_rl
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        cfg = compose(config_name="ppo", overrides=[*QUICK, *override.split()],
                      return_hydra_config=True)
    # as the app sees it (the method's name reads hydra's choices), whichever test ran first
    HydraConfig.instance().set_config(cfg)
    with open_dict(cfg):
        del cfg["hydra"]
    with pytest.raises(UserError, match=re.escape(message)):
        validate(cfg, embedding_name(cfg))
        validate_rl(cfg)


def test_a_bad_rl_value_is_one_line(tmp_path, capsys):
    # through the command's entry point, in this process (the check runs before Hydra)
    from embedrl.rl.__main__ import cli
    override, message = "rl.reward=fun", "rl.reward = 'fun': expected one of paper, progress"
    assert cli([*QUICK, override, f"hydra.run.dir={tmp_path / 'r'}"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and message in err and err.strip().count("\n") == 0, err
    assert not (tmp_path / "r").exists()
