"""numba's cache follows every file a kernel compiles from (``embedrl.kernel_cache``).

A copy of the package goes to a temporary folder, with a kernel of its own beside the real
ones (``probe``: cached, and inlining the fast loop's real helper ``robot.rect_distances``
from another file).  A process runs it, compiling it into the copy's cache; the helper is
edited; a new process runs it again.  With the keyed cache it recompiles and returns the
edited answer; with numba's own locators (the copy's ``register`` turned off: the control,
so the test is seen to fail where the hazard is) the second process runs the stale code.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import embedrl
from embedrl.kernel_cache import kernel_sources

PACKAGE = Path(embedrl.__file__).parent
PROBE = '''
import numba
import numpy as np

from embedrl import kernel_cache  # noqa: F401
from embedrl.evolution.numba_backend.robot import rect_distances


@numba.njit(cache=True)
def probe(rects, x, y):
    out = np.empty(rects.shape[0], np.float32)
    rect_distances(rects, x, y, np.float32(0.3), out)
    return out[0]
'''
RUN = ("import numpy as np; from embedrl.evolution._probe import probe; "
       "r = np.array([[2, 0, 3, 1]], np.float32); "
       "print(probe(r, np.float32(0), np.float32(0.5)), sum(probe.stats.cache_hits.values()))")


def _copy(tmp_path: Path, keyed: bool) -> Path:
    root = tmp_path / ("keyed" if keyed else "control")
    shutil.copytree(PACKAGE, root / "embedrl", ignore=shutil.ignore_patterns("__pycache__"))
    (root / "embedrl/evolution/_probe.py").write_text(PROBE)
    if not keyed:
        cache = root / "embedrl/kernel_cache.py"
        cache.write_text(cache.read_text().replace("\nregister()\n", "\n"))
    return root


def _run(root: Path) -> tuple[float, int]:
    env = {**os.environ, "PYTHONPATH": str(root), "NUMBA_CACHE_DIR": str(root / "numba")}
    out = subprocess.run([sys.executable, "-c", RUN], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    value, hits = out.stdout.split()
    return float(value), int(hits)


def _edit_helper(root: Path) -> None:
    robot = root / "embedrl/evolution/numba_backend/robot.py"
    text = robot.read_text()
    edited = text.replace("out[r] = F32(math.hypot(dx, dy))",
                          "out[r] = F32(math.hypot(dx, dy)) + F32(1)")
    assert edited != text
    robot.write_text(edited)


@pytest.mark.parametrize("keyed", [True, False], ids=["keyed", "numba's own (control)"])
def test_editing_a_helper_recompiles_the_kernels_that_inline_it(tmp_path, keyed):
    root = _copy(tmp_path, keyed)
    assert _run(root) == (2.0, 0)           # compiled: the distance to the block is 2
    assert _run(root) == (2.0, 1)           # a second process: read from the cache
    _edit_helper(root)
    value, hits = _run(root)
    if keyed:
        assert (value, hits) == (3.0, 0)    # recompiled from the edited helper
    else:
        assert (value, hits) == (2.0, 1)    # numba's own stamp: the stale machine code


def test_the_digest_covers_every_file_a_kernel_compiles_from():
    names = {str(p.relative_to(PACKAGE)) for p in kernel_sources()}
    # the kernels, the helpers they inline, and what those import (constants they freeze)
    assert {"evolution/numba_backend/kernels.py", "evolution/numba_backend/robot.py",
            "evolution/numba_backend/laps.py", "evolution/numba_backend/search.py",
            "evolution/numba_backend/incremental.py", "evolution/numba_backend/faults.py",
            "sim/fault_draws.py"} <= names
    for path in PACKAGE.rglob("*.py"):
        if re.search(r"^\s*@numba\.n?jit", path.read_text(), re.MULTILINE):
            assert str(path.relative_to(PACKAGE)) in names, path
            assert "from embedrl import kernel_cache" in path.read_text(), path
