"""results/portable on this machine: the cross-machine promise of portable mode, as a test.

The committed folders were made on another machine (``machines.jsonl`` says which) with
``portable=true``.  Condition 1 of them (IBP.6 in two_obstacles, 4 runs; the quickest of the
five) is made again here: a fresh run to 24 evaluations against ``1/from``, and a copy of
the committed ``1/from`` continued to 48 against ``1/to``, every file of the byte promise
compared (``scripts/compare_folders.py``: metrics.csv, fitness.npy, best_genomes.csv, the
checkpoint's contents, the digests of the readings the run collected).  Exact, on purpose:
under the pins every x86-64 CPU with AVX2 computes on the same code path, which is what
portable mode promises (docs/reproducibility.md); a machine where this fails breaks it.
The suite runs portable, so the runs here are pinned.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from embedrl import portable

ROOT = Path(__file__).parents[1]
EVIDENCE = ROOT / "results/portable/1"
CONDITION = ["arena=two_obstacles", "embedding=identity", "sensors=6", "runs=4"]
sys.path.insert(0, str(ROOT / "scripts"))
from compare_folders import cache_digests, compare  # noqa: E402

pytestmark = pytest.mark.skipif(not portable.active(), reason="the suite runs unpinned")


def _run(folder: Path, evals: int, cache: Path) -> None:
    env = {**os.environ, "EMBEDRL_CACHE": str(cache)}
    out = subprocess.run([sys.executable, "-m", "embedrl", *CONDITION, "portable=true",
                          f"max_evals={evals}", f"hydra.run.dir={folder}"], env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]


def test_a_fresh_run_and_a_continued_one_are_the_committed_bytes(tmp_path):
    fresh = tmp_path / "from"
    _run(fresh, 24, tmp_path / "cache-from")
    assert compare(EVIDENCE / "from", fresh) == []
    digests = (EVIDENCE / "from.cache.sha256").read_text().split()
    assert cache_digests(tmp_path / "cache-from") == [" ".join(digests[i:i + 2])
                                                      for i in range(0, len(digests), 2)]
    continued = tmp_path / "to"
    shutil.copytree(EVIDENCE / "from", continued)
    _run(continued, 48, tmp_path / "cache-to")
    assert compare(EVIDENCE / "to", continued) == []
