"""Old folders and checkpoints, read through ``evolution/legacy.py`` alone.

- A committed folder of each family under results/ replays from its fitness record to the
  best fitness its best_genomes.csv holds, digit for digit, and to its best genomes (the
  optimizer asks what it asked then, told what it was told: no simulation).  The folders
  were made on other machines, unpinned, and the optimizer's asks go through numpy's SIMD
  loops and OpenBLAS, whose code path is the CPU's: on an AVX-512 machine (numpy dispatching
  AVX512_ICL) Alloc.3's genomes replay 6.4e-13 and IBP.24+sep_cma's 6.7e-16 from the ones
  committed, and with OpenBLAS's SkylakeX kernels Alloc.3's 4.7e-10 (docs/reproducibility.md,
  scripts/replay_drift.py).  So unpinned the genomes are held within ``CROSS_MACHINE`` (1e-8,
  20 times the largest seen, on genomes of order 1), and exactly where the suite runs
  portable (its default): the pinned path is the same on every x86-64 CPU with AVX2, and it
  replays these folders exactly.
  The paper's grid within 1e-8 (its rounds were continued on other machines: 3e-9 seen); the
  robustness runs (made before ``es.kind`` existed, by 3687ee6) not at all: 18 of their 20
  runs' genomes differ, on 3445063 too, so only their fitness is held.
- A checkpoint of the oldest layout (no fitness, provenance, embeddings, online rows)
  becomes a ``RunState`` with their values for such a run.
- A pickle that names ``embedrl.evolution.loop.SeededNormal`` (checkpoints from before the
  optimizers were a group) still loads.
"""

from __future__ import annotations

import io
import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest

from embedrl import portable
from embedrl.evolution.checkpoint import RunFolder
from embedrl.evolution.legacy import CheckpointUnpickler, read_config, upgrade_config, upgrade_state
from embedrl.evolution.loop import replay
from embedrl.evolution.optimizers import make_optimizer
from embedrl.evolution.rebuild import best_genomes
from embedrl.evolution.spec import RunSpec
from embedrl.evolution.state import RunState
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation

RESULTS = Path(__file__).parents[1] / "results"
# one folder of each family whose policy needs no fitted embedding (a replay fits nothing,
# but the genome's length is the policy's), and how close its replayed genomes must be
# (None: not compared; the module's docstring says why)
CROSS_MACHINE = 1e-8
PINNED = 0.0 if portable.active() else CROSS_MACHINE
FOLDERS = {"paper/two_obstacles/IBP.6": 1e-8, "allocation/one_obstacle/Alloc.3": PINNED,
           "optimizers/one_obstacle/IBP.6+pgpe": PINNED,
           "optimizers/one_obstacle/IBP.24+sep_cma": PINNED,
           "robustness/one_obstacle/IBP.6+noise0.05": None}


def _n_params(spec) -> int:
    n = spec.policy.n_instances
    if spec.policy.kind == "allocation":
        return Allocation(int(spec.policy.k), n).n_params
    return IBP(n, spec.sensors).n_params


@pytest.mark.parametrize("name, close", FOLDERS.items())
def test_a_committed_folder_replays_to_its_best_genomes(name, close, tmp_path):
    folder = tmp_path / "job"
    shutil.copytree(RESULTS / name / "seed0", folder)
    spec = RunSpec.from_config(read_config(folder / "config.yaml"), process=False)
    optimizer = make_optimizer(spec.es)
    n = _n_params(spec)
    state = RunState.start(strategies=optimizer.start(n, spec.seed, spec.runs),
                           runs=spec.runs, n_params=n, x0=float(spec.es["x0"]))
    record = RunFolder(folder).fitness_record()
    replay(optimizer, state, record, spec, RunFolder(folder))
    fitness, genomes = best_genomes(RESULTS / name / "seed0")
    assert state.generation == record.shape[0]
    assert np.array_equal(np.array(state.best_so_far), fitness)
    if close is not None:
        assert np.abs(np.stack(state.best_genome) - genomes).max() <= close
    # metrics.csv cut to the replayed generations: all of them, so the same bytes
    assert (folder / "metrics.csv").read_bytes() == \
        (RESULTS / name / "seed0/metrics.csv").read_bytes()


def test_an_old_config_takes_the_values_its_run_had():
    old = {"policy": {"n_instances": 5}, "es": {"x0": 0.5}, "online": {"mode": False}}
    new = upgrade_config(old)
    assert new["policy"]["kind"] == "ibp" and new["es"]["kind"] == "cma"
    assert new["online"]["mode"] == "off"                 # YAML 1.1's bare off
    assert new["faults"]["kind"] == "none"
    assert upgrade_config({"policy": {"n_instances": 5}})["online"]["mode"] == "off"
    assert upgrade_config({"collect": {"seed": 0}})["collect"]["sensors"] == 72
    assert old == {"policy": {"n_instances": 5}, "es": {"x0": 0.5}, "online": {"mode": False}}


def test_the_oldest_checkpoint_becomes_a_run_state():
    asked = []
    saved = {"version": 1, "generation": 3, "evaluations": 36, "csv_bytes": 99,
             "strategies": ["s"], "best_so_far": [0.1], "best_genome": [np.zeros(2)]}
    state = upgrade_state(saved, lambda g: asked.append(g) or [{"first_generation": 1}])
    assert state.fitness is None and state.embeddings is None and state.online_rows == []
    assert asked == [3] and state.provenance == [{"portable": "false", "first_generation": 1}]
    assert (state.generation, state.evaluations, state.csv_bytes) == (3, 36, 99)


def test_a_pickle_naming_the_old_place_of_seeded_normal_loads():
    from embedrl.evolution.optimizers.pycma_es import SeededNormal
    data = pickle.dumps(SeededNormal, protocol=0)       # text opcodes: the name is plain
    old = data.replace(b"embedrl.evolution.optimizers.pycma_es", b"embedrl.evolution.loop")
    assert old != data
    assert CheckpointUnpickler(io.BytesIO(old)).load() is SeededNormal
