"""The import graph: the layers of the README's layout table (import-linter's contracts in
pyproject.toml, imports inside functions counted), and start-ups that do not wait for torch
or numba."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import embedrl

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = Path(embedrl.__file__).resolve().parent
HEAVY = ("torch", "numba")


def lint_imports(package_parent: Path) -> subprocess.CompletedProcess:
    lint = Path(sys.executable).with_name("lint-imports")
    assert lint.is_file(), "import-linter is missing: pip install -e '.[dev]'"
    return subprocess.run([str(lint), "--config", str(ROOT / "pyproject.toml"), "--no-cache"],
                          capture_output=True, text=True, cwd=package_parent, timeout=300,
                          env={"PYTHONPATH": str(package_parent), "PATH": ""})


def test_the_package_keeps_its_layers():
    r = lint_imports(PACKAGE.parent)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert re.search(r"Contracts: \d+ kept, 0 broken", r.stdout), r.stdout[-2000:]


@pytest.mark.parametrize("module, line, broken", [
    # an upward import, inside a function as most of the old ones were
    ("sim/arena_file.py", "def _upward():\n    from embedrl.report import draw  # noqa\n",
     "the package's layers"),
    # a circle of two siblings
    ("sim/physics.py", "from embedrl.sim import world  # noqa\n",
     "no module of a package imports its siblings in a circle"),
    # the numba backend reaching up into the loop
    ("evolution/numba_backend/robot.py", "import embedrl.evolution.loop  # noqa\n",
     "evolution's layers"),
])
def test_a_broken_layer_fails_the_check(tmp_path, module, line, broken):
    shutil.copytree(PACKAGE, tmp_path / "embedrl",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    with open(tmp_path / "embedrl" / module, "a") as f:
        f.write("\n\n" + line)
    r = lint_imports(tmp_path)
    assert r.returncode == 1, r.stdout[-2000:]
    assert f"{broken} BROKEN" in " ".join(r.stdout.split()), r.stdout[-3000:]


def heavy_imports(importtime: str) -> list[str]:
    """The heavy top-level packages a ``python -X importtime`` run's stderr shows loaded."""
    return [name for name in HEAVY
            if re.search(rf"^import time:.*\|\s+{name}$", importtime, re.MULTILINE)]


def run_importtime(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-X", "importtime", "-m", *args],
                          capture_output=True, text=True, cwd=cwd, timeout=300)


def test_importtime_sees_torch_where_it_loads(tmp_path):
    # the probe itself can fail: a command that needs torch shows it
    r = subprocess.run([sys.executable, "-X", "importtime", "-c", "import torch, numba"],
                       capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert heavy_imports(r.stderr) == ["torch", "numba"]


def test_pycma_loads_without_scipy_stats_and_still_uses_its_tau(tmp_path):
    # a run's strategies, and a checkpoint that holds them, import pycma without the
    # scipy.stats it loads at its top (0.7 s of every IBP.j run's start); pycma's Kendall
    # tau is still scipy's (its own fallback differs where there are ties), and scipy.stats
    # the real one when something asks for it afterwards
    code = ("import sys, embedrl\n"
            "from embedrl.evolution.optimizers.pycma_es import CMA\n"
            "CMA({'x0': 0.0, 'sigma0': 0.3, 'popsize': 6}).start(3, seed=0, runs=1)\n"
            "print('scipy.stats' in sys.modules)\n"
            "from cma import fitness_models\n"
            "x, y = [1, 1, 2, 3, 3], [1, 2, 2, 3, 1]\n"
            "tau = fitness_models.kendall_tau(x, y)\n"
            "from scipy.stats import kendalltau\n"
            "print(tau == kendalltau(x, y)[0], tau != fitness_models._kendall_tau(x, y))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.split() == ["False", "True", "True"]


@pytest.mark.parametrize("args", [
    ["embedrl", "--help"],
    ["embedrl", "--cfg", "job"],
    ["embedrl.report", "--help"],
    ["embedrl.evaluate", "--help"],
    ["embedrl.render", "--help"],
    ["embedrl.rl", "--help"],
    ["embedrl.rl", "--cfg", "job"],
], ids=" ".join)
def test_help_and_cfg_load_neither_torch_nor_numba(tmp_path, args):
    r = run_importtime(args, tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert heavy_imports(r.stderr) == [], args


@pytest.mark.parametrize("args, message", [
    (["embedrl", "sensors=7"], "sensors = 7: expected a divisor of 72"),
    (["embedrl", "device=tpu"], "device = 'tpu': expected cpu or cuda"),
    (["embedrl", "sim.dt=-1"], "sim.dt = -1"),
    (["embedrl", "es.sigma0=-1"], "es.sigma0 = -1"),
    (["embedrl", "collect.n_d=1"], "collect.n_d = 1: expected an integer >= 2"),
    (["embedrl", "collect.arena=mars"], "collect.arena: unknown arena 'mars'"),
    (["embedrl", "faults=dead", "faults.p=2"], "faults.p = 2"),
    (["embedrl", "logger.kind=paper"], "logger.kind = 'paper'"),
    (["embedrl", "engine.cached=1"], "engine.cached = 1"),
    (["embedrl", "online=align", "online.every=0"], "online.every = 0"),
    (["embedrl", "-m", "sensors=24,5"], "sensors = 5: expected a divisor of 72"),
    # what needs the embedding's class: built, its parameters and readings checked, the
    # loop engine takes chosen, all before torch or numba loads
    (["embedrl", "embedding=isomap", "collect.n_d=5"], "collect.n_d = 5"),
    (["embedrl", "embedding=isomap", "embedding.projection=native", "engine.kind=fast"],
     "engine.kind = fast does not serve Isomap"),
    (["embedrl", "embedding=identity", "online=align"], "online=align refits an embedding"),
    (["embedrl", "-m", "embedding=identity,isomap", "embedding.n_neighbors=0"],
     "n_neighbors"),
    (["embedrl.rl", "rl.lr=-1"], "rl.lr = -1"),
    (["embedrl.report", "no_such_folder"], "no_such_folder is not a folder"),
    (["embedrl.evaluate", "no_such_folder", "faults=dead"], "no_such_folder is not a folder"),
], ids=lambda a: " ".join(a) if isinstance(a, list) else None)
def test_a_bad_value_is_one_line_without_torch_or_numba(tmp_path, args, message):
    r = run_importtime(args, tmp_path)
    lines = [line for line in r.stderr.splitlines() if not line.startswith("import time:")]
    assert r.returncode == 2 and len(lines) == 1 and message in lines[0], lines
    assert heavy_imports(r.stderr) == [], args


def test_a_sweeps_check_of_every_job_loads_neither_torch_nor_numba(tmp_path):
    """The multirun parent checks each job's values before Hydra launches any (the
    embedding built, its parameters against the sensors and readings, the loop ``engine``
    takes): it launches the jobs without waiting for torch or numba, which each job loads."""
    code = ("import sys\nfrom embedrl.app.main import check_command_line\n"
            "check_command_line(sys.argv[1:])\n"
            "print(' '.join(m for m in ('torch', 'numba') if m in sys.modules) or 'neither')")
    sweep = ["-m", "embedding=identity,isomap,kpca", "sensors=6,24", "dim=2", "runs=2",
             "engine.kind=fast", f"hydra.sweep.dir={tmp_path / 'sweep'}"]
    r = subprocess.run([sys.executable, "-c", code, *sweep], capture_output=True, text=True,
                       cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.split() == ["neither"]


def test_a_finished_run_started_again_loads_neither_torch_nor_numba_and_says_the_same(
        tmp_path, caplog):
    """A run found done (its done.json) is answered without torch, numba or cma: the same
    summary line as the whole look at its checkpoint gives, and every file as it was."""
    from embedrl.app.main import run_experiment
    from embedrl.config import compose
    out = tmp_path / "run"
    job = ["arena=one_obstacle", "embedding=identity", "sensors=3", "runs=2", "max_evals=8",
           "sim.max_steps=200", "collect.pool=3000", "collect.n_d=300", "es.popsize=4"]
    run_experiment(compose(job), out)
    kept = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert "done.json" in kept and "checkpoint.pkl" in kept

    quick = run_importtime(["embedrl", *job, f"hydra.run.dir={out}"], tmp_path)
    assert quick.returncode == 0, quick.stderr[-2000:]
    assert heavy_imports(quick.stderr) == []
    assert not re.search(r"^import time:.*\|\s+cma$", quick.stderr, re.MULTILINE)
    assert {p.name: p.read_bytes() for p in out.iterdir()
            if p.is_file() and p.name != "embedrl.log"} == kept      # Hydra's log: new
    said = [line.split(" - ", 1)[1] for line in (quick.stdout + quick.stderr).splitlines()
            if "best fitness" in line]
    (out / "done.json").unlink()            # the whole look: the checkpoint loaded
    with caplog.at_level("INFO", logger="embedrl"):
        run_experiment(compose(job), out)
    assert said == [r.getMessage() for r in caplog.records if "best fitness" in r.getMessage()]
    assert (out / "done.json").read_bytes() == kept["done.json"]   # written again, the same

    # what the checkpoint's objects are not needed to refuse: one line each, before torch
    refused = run_importtime(["embedrl", *job, "max_evals=16", "portable=false",
                              f"hydra.run.dir={out}"], tmp_path)
    (out / "checkpoint.pkl").write_bytes(b"garbage")
    damaged = run_importtime(["embedrl", *job, f"hydra.run.dir={out}"], tmp_path)
    for r, message in ((refused, "was run with portable=true"),
                       (damaged, "checkpoint.pkl is damaged (not an embedrl cache file)")):
        lines = [line for line in r.stderr.splitlines() if not line.startswith("import time:")]
        assert r.returncode == 2 and len(lines) == 1 and message in lines[0], lines
        assert heavy_imports(r.stderr) == []


def test_config_sits_below_what_it_checks():
    # every layer reports its user's errors through config.UserError: config imports only
    # where the configs live, and how Hydra reads their files
    import ast
    tree = ast.parse((PACKAGE / "config.py").read_text())
    names = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    names |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert {n for n in names if n.startswith("embedrl")} <= {"embedrl.paths",
                                                             "embedrl.hydra_files"}


def lazy_imports_without_a_reason(root: Path) -> list[str]:
    """Imports inside functions not under a ``# lazy: why`` comment (one comment may head a
    block of imports)."""
    import ast
    missing = []
    for path in sorted(root.rglob("*.py")):
        lines = path.read_text().splitlines()
        tree = ast.parse("\n".join(lines))
        imports = {n.lineno: n for n in ast.walk(tree)
                   if isinstance(n, ast.Import | ast.ImportFrom)}
        starts = {n.lineno for n in imports.values()}
        ends = {n.end_lineno: n.lineno for n in imports.values()}
        for fn in ast.walk(tree):
            if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            for node in ast.walk(fn):
                if not isinstance(node, ast.Import | ast.ImportFrom) or "# lazy" in lines[
                        node.lineno - 1]:
                    continue
                line = node.lineno - 1             # walk up over the block's imports
                while line in ends or line in starts or (
                        line >= 1 and not lines[line - 1].strip() and line - 1 in ends):
                    line = ends.get(line, line) - 1
                above = lines[line - 1].strip() if line >= 1 else ""
                while above.startswith("#") and not above.startswith("# lazy") and line > 1:
                    line -= 1                       # a comment of several lines
                    above = lines[line - 1].strip()
                if not above.startswith("# lazy"):
                    missing.append(f"{path.relative_to(root.parent)}:{node.lineno}")
    return missing


def test_every_import_inside_a_function_says_why():
    # imports go at the top of a module; one that waits says why (start-up, an optional extra)
    assert lazy_imports_without_a_reason(PACKAGE) == []


def test_an_unexplained_import_inside_a_function_is_found(tmp_path):
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "m.py").write_text(
        "def a():\n    # lazy: torch is heavy\n    import torch\n    import numba\n\n"
        "def b():\n    import os\n    return os\n")
    assert lazy_imports_without_a_reason(tmp_path / "pkg") == ["pkg/m.py:7"]


def test_the_collector_is_paused_in_the_block_then_on_with_what_survived_frozen():
    """embedrl.lazy.collector_paused, in a fresh process (this one froze its heap at its
    start): paused inside; after it, a cycle made inside collected, what lives frozen, the
    collector on; a second block, or one in a process whose collector is off, as it is."""
    code = """
import gc, weakref
from embedrl.lazy import collector_paused
class Node:
    pass
assert gc.isenabled() and gc.get_freeze_count() == 0
kept = Node()
with collector_paused():
    inside = gc.isenabled()
    cycle = Node(); cycle.self = cycle; dead = weakref.ref(cycle); del cycle
after = [gc.isenabled(), dead() is None, gc.get_freeze_count() > 0]
after.append(any(o is kept for o in gc.get_objects()))     # frozen: not tracked
with collector_paused():
    again = gc.isenabled()
gc.unfreeze()
gc.disable()
with collector_paused():
    off = gc.isenabled()
print(inside, after, again, off, gc.isenabled(), gc.get_freeze_count())
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "[True,", "True,", "True,", "False]", "True",
                                  "False", "False", "0"]
