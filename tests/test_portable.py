"""Portable mode (``embedrl.portable``): decided at a process's start, pinned before the
libraries load, recorded in the folder, and kept by a folder that was made with it.

Each case is a process of its own (the mode is a property of a process): the mode its
command line gives, the code path each library then takes (numba's CPU, torch's ATen
capability, numpy's dispatch targets, OpenBLAS's core), what a run folder records of it
(provenance.csv's ``portable``, machines.jsonl), and the refusals, each one line.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from embedrl import portable
from embedrl.paths import conf_dir

QUICK = ["arena=one_obstacle", "embedding=identity", "sensors=6", "runs=2", "sim.max_steps=300",
         "collect.pool=3000", "collect.n_d=400"]


def _env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("EMBEDRL_PORTABLE", "EMBEDRL_PINNED", *portable.PINS)}
    return {**env, **extra}


def _machine(*args, **env) -> dict:
    out = subprocess.run([sys.executable, "-m", "embedrl.portable", *args],
                         env=_env(**env), capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_the_config_s_default_is_the_mode_the_process_started_in(monkeypatch):
    from embedrl.config import compose
    assert compose([]).portable is portable.active()
    for env, mode in (("0", False), ("1", True)):
        monkeypatch.setenv("EMBEDRL_PORTABLE", env)
        assert compose([]).portable is mode
    assert compose(["portable=false"]).portable is False


@pytest.mark.parametrize("args, env, mode", [
    ((), {}, portable.DEFAULT),
    (("portable=false",), {}, False),
    (("portable=true",), {"EMBEDRL_PORTABLE": "0"}, True),     # the command line first
    ((), {"EMBEDRL_PORTABLE": "0"}, False),
])
def test_the_mode_comes_from_the_command_line_then_the_environment(args, env, mode):
    record = _machine(*args, **env)
    assert record["portable"] is mode
    isa = record["isa"]
    if mode:        # every library on the x86-64-v3 path, whatever this CPU has beyond it
        assert isa["numba"] == "haswell" and isa["numba_features"] == "pinned"
        assert isa["torch"] == "AVX2"
        assert not {"X86_V4", "AVX512_ICL", "AVX512_SPR"} & set(isa["numpy"].split())
        assert all(b.endswith(":Haswell") for b in isa["blas"] if b.startswith("openblas"))
        assert record["pins"] == portable.PINS
    else:
        assert isa["numba"] == "host" and "NUMBA_CPU_NAME" not in record["pins"]


def test_unpinned_again_keeps_what_the_user_had_set(monkeypatch):
    """A pinned parent's child started portable=false drops the pins the parent set, not a
    variable the user had set to the same value before (OPENBLAS_CORETYPE here)."""
    out = subprocess.run(
        [sys.executable, "-c", "import os, subprocess, sys, embedrl;"
         "print(subprocess.run([sys.executable, '-m', 'embedrl.portable', 'portable=false'],"
         " capture_output=True, text=True).stdout)"],
        env=_env(OPENBLAS_CORETYPE="Haswell", EMBEDRL_PORTABLE="1"), capture_output=True,
        text=True, timeout=300)
    record = json.loads(out.stdout)
    assert record["portable"] is False and record["pins"] == {"OPENBLAS_CORETYPE": "Haswell"}


def _evolve(folder: Path, evals: int, *extra: str, env: dict | None = None):
    return subprocess.run([sys.executable, "-m", "embedrl", *QUICK, f"max_evals={evals}",
                           f"hydra.run.dir={folder}", *extra], env=_env(**(env or {})),
                          capture_output=True, text=True, timeout=600)


def test_a_portable_folder_records_its_machine_and_refuses_an_unpinned_continuation(tmp_path):
    folder = tmp_path / "run"
    first = _evolve(folder, 14, "portable=true")
    assert first.returncode == 0, first.stderr
    assert (folder / "provenance.csv").read_text().splitlines()[1].endswith(",true")
    machines = [json.loads(line) for line in (folder / "machines.jsonl").read_text().splitlines()]
    assert machines[0]["from_generation"] == 1 and machines[0]["portable"] is True
    assert machines[0]["isa"]["torch"] == "AVX2" and machines[0]["cpu"]
    refused = _evolve(folder, 28, "portable=false")
    assert refused.returncode == 2
    assert refused.stderr.strip().splitlines() == [
        f"error: {folder} was run with portable=true (provenance.csv); continue it with "
        "portable=true, or copy it to continue unpinned elsewhere"]
    assert _evolve(folder, 28, "portable=true").returncode == 0


def test_an_unpinned_folder_continued_portable_says_from_where(tmp_path):
    # the reference loop: the fast loop's kernels are compiled once for the suite, pinned
    # (tests/warm_kernels.py), and an unpinned process would compile them all again (15 s
    # of CPU on a clean clone) for what this test asks of the folder's provenance
    folder, loop = tmp_path / "run", "engine.kind=reference"
    assert _evolve(folder, 14, "portable=false", loop).returncode == 0
    went_on = _evolve(folder, 28, "portable=true", loop)
    assert went_on.returncode == 0
    said = went_on.stdout + went_on.stderr
    assert "generations 1 to 1 were computed unpinned (portable=false); they continue " \
        "portable from generation 2" in said
    rows = (folder / "provenance.csv").read_text().splitlines()
    assert [r.rsplit(",", 1)[1] for r in rows[1:]] == ["false", "true"]


def test_a_process_that_loaded_numpy_first_cannot_run_portable():
    """A script that imports numpy before embedrl is unpinned: asked for portable=true, the
    run says so in one line (and what to do) instead of computing other bytes."""
    code = ("import numpy, embedrl; from embedrl.portable import check; print(check(True))")
    out = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True,
                         text=True, timeout=120)
    line = out.stdout.strip()
    assert "\n" not in line and line.startswith("portable=true, but this process started")
    assert "numpy" in line


def test_portable_cannot_be_swept(tmp_path):
    out = subprocess.run([sys.executable, "-m", "embedrl", "-m", *QUICK, "portable=true,false",
                          f"hydra.sweep.dir={tmp_path}"], env=_env(), capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        "error: portable=true,false: a process is pinned when it starts, so portable is not "
        "swept; run one sweep with portable=true and one with portable=false"]


def test_ray_workers_get_the_driver_s_mode_and_pins():
    from embedrl.paths import worker_env
    env = worker_env()
    assert env["EMBEDRL_PORTABLE"] == ("1" if portable.active() else "0")
    if portable.active():
        assert {k: env[k] for k in portable.PINS} == portable.PINS
    cfg = OmegaConf.load(conf_dir() / "hydra/launcher/ray.yaml")
    assert OmegaConf.to_container(cfg.ray.init.runtime_env, resolve=True)["env_vars"] == env


def test_cache_entries_of_a_portable_process_are_its_own(monkeypatch):
    from embedrl.cache import key_of
    monkeypatch.setenv("EMBEDRL_PORTABLE", "1")
    pinned = key_of({"a": 1})
    monkeypatch.setenv("EMBEDRL_PORTABLE", "0")
    assert key_of({"a": 1}) != pinned


def test_a_cpu_without_avx2_is_refused_in_one_line(monkeypatch):
    if not portable.active():
        pytest.skip("the suite runs unpinned")
    monkeypatch.setattr(portable, "_cpu", lambda: ("an old CPU", {"sse4_2", "avx"}))
    assert portable.check(True) == ("portable=true needs an x86-64 CPU with AVX2, FMA and "
                                    "BMI2; this one has not")
    assert portable.check(False).startswith("portable=false, but this process started pinned")
