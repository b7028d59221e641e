"""How far a committed folder's replayed genomes land from its best_genomes.csv on this
process's code paths (tests/test_legacy.py's replay, printed): ``python
scripts/replay_drift.py`` under an emulated machine's switch (scripts/emulated_suite.sh's)."""

# ruff: noqa: I001  (embedrl before numpy: importing it first is what pins a process)
from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

import embedrl  # noqa: F401
import numpy as np

ROOT = Path(__file__).parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from test_legacy import FOLDERS, _n_params  # noqa: E402

from embedrl import portable  # noqa: E402
from embedrl.evolution.checkpoint import RunFolder  # noqa: E402
from embedrl.evolution.legacy import read_config  # noqa: E402
from embedrl.evolution.loop import replay  # noqa: E402
from embedrl.evolution.optimizers import make_optimizer  # noqa: E402
from embedrl.evolution.rebuild import best_genomes  # noqa: E402
from embedrl.evolution.spec import RunSpec  # noqa: E402
from embedrl.evolution.state import RunState  # noqa: E402

for name in FOLDERS:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "job"
        shutil.copytree(ROOT / "results" / name / "seed0", folder)
        spec = RunSpec.from_config(read_config(folder / "config.yaml"), process=False)
        optimizer = make_optimizer(spec.es)
        n = _n_params(spec)
        state = RunState.start(strategies=optimizer.start(n, spec.seed, spec.runs),
                               runs=spec.runs, n_params=n, x0=float(spec.es["x0"]))
        replay(optimizer, state, RunFolder(folder).fitness_record(), spec, RunFolder(folder))
        _, genomes = best_genomes(ROOT / "results" / name / "seed0")
        drift = float(np.abs(np.stack(state.best_genome) - genomes).max())
        print(f"{name}: {drift:.1e} (portable {portable.active()}, "
              f"{portable.check(portable.active()) or 'pins took'})")
