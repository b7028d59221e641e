"""A kill soak: a small multirun (4 jobs, joblib, 2 workers) killed with SIGKILL at 10
random moments and started again each time ends with every job's metrics.csv,
best_genomes.csv and fitness.npy byte for byte those of the same sweep never killed.

The moments are drawn (seeded) from the sweep's own timing, measured first: a random
fraction of a launch's lifetime, so that the kills land in the launcher's start, in the
jobs' stages 1 and 2, inside generations and between their writes, and the work advances
a little between them.  The count of kills survived is printed at the end of the
run (conftest.py).
"""

import os
import random
import signal
import subprocess
import sys
import time

import pytest
from budget import scaled

pytest.importorskip("hydra_plugins.hydra_joblib_launcher")

SWEEP = ["-m", "arena=one_obstacle", "embedding=identity", "sensors=3,6", "seed=0,1",
         "runs=2", "max_evals=60", "sim.max_steps=300", "collect.pool=3000", "collect.n_d=300",
         "es.popsize=6", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2"]
JOBS = [f"one_obstacle/IBP.{s}/seed{seed}" for s in (3, 6) for seed in (0, 1)]
FILES = ("metrics.csv", "best_genomes.csv", "fitness.npy")
KILLS = scaled(10)       # EMBEDRL_EXAMPLES scales it with the other generated counts
# (10 at the default budget: 20 took 290 to 465 s and 12 took 230 s of a suite that must stay
# under ten minutes, nine tenths of a launch being its start; EMBEDRL_EXAMPLES=40 gives 20)


def _start(folder, cwd):
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "NUMBA_NUM_THREADS": "1",
           "OMP_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-m", "embedrl", *SWEEP,
                             f"hydra.sweep.dir={folder}"], cwd=cwd, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)       # its own group: workers die too


def _finish(folder, cwd):
    proc = _start(folder, cwd)
    _, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err[-3000:]


@pytest.mark.slow
def test_a_sweep_killed_again_and_again_ends_byte_for_byte_as_one_never_killed(tmp_path, tally):
    t0 = time.time()
    _finish(tmp_path / "whole", tmp_path)
    # each kill lands at a random fraction of a launch's lifetime, at first that of the
    # whole sweep; a launch that ends before its kill (the sweep is further on, or the
    # machine less busy than when it was measured) shortens the lifetime for the next, so
    # that nearly every launch is killed and few are waited on after they ended
    lifetime = time.time() - t0
    rng = random.Random(26)
    killed = tmp_path / "killed"
    kills = launches = 0
    for _ in range(3 * KILLS):
        proc = _start(killed, tmp_path)
        launches += 1
        started = time.time()
        time.sleep(rng.uniform(0.1, 0.95) * lifetime)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            kills += 1
        else:
            lifetime = 0.9 * (time.time() - started)
        proc.communicate(timeout=120)
        if kills == KILLS:
            break
    assert kills == KILLS
    tally["kill soak: SIGKILLs of a 4-job joblib sweep survived"] += kills
    tally["kill soak: launches it took (each killed or ended)"] += launches
    _finish(killed, tmp_path)
    for job in JOBS:
        for name in FILES:
            assert (killed / job / name).read_bytes() == (tmp_path / "whole" / job / name
                                                          ).read_bytes(), (job, name)
