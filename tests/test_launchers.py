"""Hydra's launchers as a cluster user meets them: Ray on a local instance, Ray joining a head
started the usual way (``ray start --head``), and submitit's local executor (Slurm's path,
run here). A file of its own: these are the suite's heaviest single tests, and another worker
can run test_app.py beside them."""

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from test_app import TINY

from embedrl.portable import PINS, active

SWEEP = [*TINY, "sensors=3,4", "hydra.sweep.dir=multirun/r"]


def sweep(args, cwd, env=None, timeout=900):
    env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
    return subprocess.run([sys.executable, "-m", "embedrl", "-m", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout, env=env)


def assert_both_jobs(folder: Path, r):
    assert r.returncode == 0, r.stderr[-3000:]
    for method in ("IBP.3", "IBP.4"):
        assert (folder / f"multirun/r/one_obstacle/{method}/seed0/metrics.csv").is_file()


def ray_temp_dir() -> str:
    # Ray's sockets live under its temp dir, and a Unix socket's path is limited to 107 bytes:
    # pytest's tmp_path is too deep
    return tempfile.mkdtemp(prefix="ray", dir="/tmp")


@pytest.mark.slow
def test_ray_sweep_on_a_local_instance(tmp_path):
    """address=local: a fresh instance whatever another process left behind (a head that ended
    without `ray stop` leaves /tmp/ray/ray_current_cluster, and a bare ray.init() would try it)."""
    pytest.importorskip("hydra_plugins.hydra_ray_launcher")
    temp = ray_temp_dir()
    try:
        r = sweep([*SWEEP, "hydra/launcher=ray", "hydra.launcher.ray.init.address=local",
                   "hydra.launcher.ray.init.object_store_memory=78643200",
                   "+hydra.launcher.ray.init.num_cpus=1",   # one worker: one torch import
                   "+hydra.launcher.ray.init.include_dashboard=false",
                   f"+hydra.launcher.ray.init._temp_dir={temp}"], tmp_path)
    finally:
        shutil.rmtree(temp, ignore_errors=True)
    assert_both_jobs(tmp_path, r)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def ray_head():
    """`ray start --head --block` in a process group of its own, stopped by its id (never `ray
    stop`, which would stop every Ray instance on the machine, another test's too). Its
    environment has no EMBEDRL_CACHE and none of portable mode's pins: the sweep's cache and
    mode must reach the workers by the launcher."""
    pytest.importorskip("hydra_plugins.hydra_ray_launcher")
    temp, port = ray_temp_dir(), free_port()
    unset = {"RAY_ADDRESS", "EMBEDRL_CACHE", "EMBEDRL_PORTABLE", "EMBEDRL_PINNED", *PINS}
    env = {k: v for k, v in os.environ.items() if k not in unset}
    log = Path(temp) / "head.log"
    head = subprocess.Popen(
        [str(Path(sys.executable).parent / "ray"), "start", "--head", f"--port={port}",
         "--num-cpus=1", "--include-dashboard=false", "--disable-usage-stats",
         f"--temp-dir={temp}", "--block"],
        stdout=log.open("w"), stderr=subprocess.STDOUT, env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while "Ray runtime started" not in log.read_text():
            assert head.poll() is None and time.monotonic() < deadline, log.read_text()[-2000:]
            time.sleep(0.5)
        yield f"127.0.0.1:{port}"
    finally:
        # SIGKILL: after a SIGTERM, gcs_server and raylet linger for more than 10 s
        os.killpg(head.pid, signal.SIGKILL)
        head.wait()
        shutil.rmtree(temp, ignore_errors=True)


@pytest.mark.slow
def test_ray_sweep_joins_a_running_head(tmp_path, ray_head):
    """The README's cluster command, unchanged (address=auto). RAY_ADDRESS names this test's
    head, which `auto` reads first, so that another Ray instance on the machine is not joined."""
    cache = tmp_path / "shared-cache"
    r = sweep([*SWEEP, "hydra/launcher=ray", "+hydra.launcher.ray.init.address=auto"],
              tmp_path, env={"RAY_ADDRESS": ray_head, "EMBEDRL_CACHE": str(cache)})
    assert_both_jobs(tmp_path, r)
    assert "object_store_memory" not in r.stderr
    assert any((cache / "readings").iterdir()), "the workers did not use the sweep's cache"
    for method in ("IBP.3", "IBP.4"):       # the workers ran pinned, as the driver
        job = tmp_path / f"multirun/r/one_obstacle/{method}/seed0"
        machine = json.loads((job / "machines.jsonl").read_text().splitlines()[0])
        assert machine["portable"] is active() and machine["pins"].keys() >= \
            (PINS.keys() if active() else set())
        assert machine["isa"]["torch"] == "AVX2" or not active()


@pytest.mark.slow
def test_submitit_local_sweep(tmp_path):
    """submitit's local executor: Slurm's launcher path (pickled jobs, one process each, logs
    in the sweep's .submitit folder) without a Slurm cluster."""
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    r = sweep([*SWEEP, "hydra/launcher=submitit_local", "hydra.launcher.timeout_min=20"],
              tmp_path)
    assert_both_jobs(tmp_path, r)
