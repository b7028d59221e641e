import atexit
import collections
import contextlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

# Under pytest-xdist (make test: two workers on two cores) every worker, and every process
# a test starts, computes on one thread: two workers with two numba and two torch threads
# each oversubscribed the cores (some tests ten times slower).  Set before torch and numba
# are imported: numba refuses a NUMBA_NUM_THREADS changed once its pool is running.
XDIST = "PYTEST_XDIST_WORKER" in os.environ
if XDIST:
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ[var] = "1"

# embedrl first: it sets the pins of portable mode (the default) before numpy, torch and
# numba load, so that the suite's own process runs as a default run does
import embedrl  # noqa: E402, F401, I001
from embedrl.lazy import collector_paused  # noqa: E402

# The libraries loaded as a job's first imports are, with the garbage collector paused and
# the heap frozen after them (pytest_configure closes it): the collections of every later
# test skip the libraries' objects
_LOADING = contextlib.ExitStack()
_LOADING.enter_context(collector_paused())
import pytest  # noqa: E402  (after the thread settings above)
import torch  # noqa: E402
from hypothesis import HealthCheck, settings  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))  # tests/reference.py

# Tests never touch the repository's cache (or a user's): one fresh cache per session,
# inherited by the subprocesses that tests start, and removed when the session's process ends.
os.environ["EMBEDRL_CACHE"] = tempfile.mkdtemp(prefix="embedrl-test-cache-")
atexit.register(shutil.rmtree, os.environ["EMBEDRL_CACHE"], ignore_errors=True)
os.environ.pop("EMBEDRL_PLUGIN_PATH", None)

# Generated cases are the same on every run (derandomized, no example database), bounded
# in number and not timed: CI's count of cases is the same each time.
import budget  # noqa: E402  (tests/ on the path above)
import counts  # noqa: E402
from budget import EXAMPLES  # noqa: E402

settings.register_profile("ci", derandomize=True, database=None, deadline=None,
                          max_examples=EXAMPLES,
                          suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.filter_too_much])
settings.load_profile("ci")

if XDIST:
    torch.set_num_threads(1)


def _import_every_local_module() -> None:
    """Hypothesis draws some values from the constants of the local modules imported so
    far (hypothesis.internal.conjecture.providers): with every embedrl module and plugin
    imported up front, a worker draws the same cases whichever files it ran before."""
    import importlib
    import pkgutil

    from embedrl.embedding.plugins import activate
    for module in pkgutil.walk_packages(embedrl.__path__, "embedrl."):
        if not module.name.endswith("__main__"):
            importlib.import_module(module.name)
    for folder in activate():
        for path in sorted(folder.glob("*.py")):
            importlib.import_module(path.stem)


def _freeze_hypothesis_constants() -> None:
    """Hypothesis adds the constants of every local module imported later, which tests do
    at run time (plugins written to temporary folders, on whichever worker runs them): a
    worker's draws, and so the counts printed, then depended on the tests it had run
    before.  The constants of the modules imported above are kept for the whole session.
    (A private name of hypothesis: where it is gone, draws are as hypothesis makes them.)"""
    import warnings

    from hypothesis.errors import HypothesisSideeffectWarning
    from hypothesis.internal.conjecture import providers
    if hasattr(providers, "_get_local_constants"):
        with warnings.catch_warnings():   # reading them here is the point, not a side effect
            warnings.simplefilter("ignore", HypothesisSideeffectWarning)
            frozen = providers._get_local_constants()
        providers._get_local_constants = lambda: frozen


_TALLY: collections.Counter = collections.Counter()


@pytest.fixture(autouse=True)
def _deterministic():
    torch.manual_seed(0)
    yield


@pytest.fixture
def hydra_logging_restored():
    """A Hydra app run in this process, its logging undone after it.  Hydra's logging config
    (``logging.config.dictConfig``) closes every handler the process has made, and absl's
    (loaded with the statistics' libraries) closes its stream then: pytest's capture file.
    So the handlers made before are hidden from it while the test runs, and given back,
    with each logger's own, after it; the handlers Hydra made are closed."""
    import logging

    def every_logger():
        return [logging.getLogger(), *map(logging.getLogger,
                                          list(logging.Logger.manager.loggerDict))]
    before = {id(lg): (list(lg.handlers), lg.level, lg.propagate) for lg in every_logger()}
    hidden, named = logging._handlerList[:], dict(logging._handlers)
    del logging._handlerList[:]
    yield
    kept = {id(ref()) for ref in hidden}
    for ref in logging._handlerList[:]:
        handler = ref()
        if handler is not None and id(handler) not in kept:
            handler.close()
    logging._handlerList[:] = hidden
    logging._handlers.clear()
    logging._handlers.update(named)
    for lg in every_logger():
        handlers, level, propagate = before.get(id(lg), ([], None, None))
        lg.handlers = list(handlers)
        if level is not None:
            lg.setLevel(level)
            lg.propagate = propagate


@pytest.fixture
def command_here(monkeypatch, capfd, hydra_logging_restored):
    """``run(cli, args, cwd=None)``: a command (``python -m embedrl ARGS``, ``embedrl.rl``,
    ``embedrl.bench``) run by its entry point ``cli(args)`` in this process, in ``cwd``: its
    exit status and what it printed, as ``subprocess.run`` gives them.  For tests of what a
    command does, not of how a process starts (each would spend 4 s of its start importing
    torch, numba and pycma); processes run sweeps in test_soak.py, test_launchers.py and the
    tutorials, and bad commands in test_bad_input.py and test_imports.py."""
    import subprocess

    def run(cli, args, cwd=None):
        if cwd is not None:
            monkeypatch.chdir(cwd)
        monkeypatch.setattr(sys, "argv", ["embedrl", *args])   # a Hydra app reads argv
        capfd.readouterr()
        try:
            status = cli(list(args))
        except SystemExit as exc:                             # a job's error: exit status 2
            status = exc.code
        out = capfd.readouterr()
        return subprocess.CompletedProcess(list(args), status, out.out, out.err)
    return run


@pytest.fixture(scope="session")
def tally():
    """Counts of generated cases and faults survived, printed at the end of the run."""
    return _TALLY


def pytest_configure(config):
    # a process that runs tests (an xdist worker, or pytest alone): every local module
    # imported and hypothesis's constants frozen before the test files are collected; make
    # test's controller runs none, and skips the 6 s that takes before its workers start
    if XDIST or not getattr(config.option, "numprocesses", None):
        _import_every_local_module()
        _freeze_hypothesis_constants()
        _LOADING.close()
        return
    _LOADING.close()
    _start_warming_kernels()


# make test's controller, before its workers start: the fast loop's kernels compiled once
# into numba's cache (tests/warm_kernels.py), not once per worker and per early subprocess.
# The workers start meanwhile (their imports and collection, some 20 s of CPU on two cores)
# and wait for it before their first test: on a clean clone the compiling (45 s of one
# core) no longer runs alone.  The wait is a shared lock on a file the compiling process
# holds exclusively for its whole life, however it ends.
WARMING = "EMBEDRL_WARMING_KERNELS"
_WARM: list = []


def _start_warming_kernels() -> None:
    import fcntl
    import subprocess
    cache = Path(os.environ["EMBEDRL_CACHE"])
    lock = os.open(cache / "warming.lock", os.O_CREAT | os.O_RDWR)
    fcntl.flock(lock, fcntl.LOCK_EX)
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    with open(cache / "warming.err", "w") as err:
        _WARM.append(subprocess.Popen(
            [sys.executable, str(Path(__file__).parent / "warm_kernels.py")], env=env,
            stdout=subprocess.DEVNULL, stderr=err, pass_fds=(lock,)))
    os.close(lock)           # the lock is the child's now: released when it exits
    os.environ[WARMING] = str(cache / "warming.lock")      # the workers inherit it


@pytest.hookimpl(tryfirst=True)
def pytest_runtestloop(session):
    path = os.environ.get(WARMING)
    if XDIST and path:      # a worker, its tests collected: the kernels compiled first
        import fcntl
        with open(path) as lock:
            fcntl.flock(lock, fcntl.LOCK_SH)


def _warming_failed() -> str | None:
    """The compiling process's last line where it failed (the tests that need the kernels
    will say why); None where it compiled them, or none was started."""
    if not _WARM or _WARM[0].wait() == 0:
        return None
    lines = (Path(os.environ["EMBEDRL_CACHE"]) / "warming.err").read_text().strip()
    return lines.splitlines()[-1] if lines else f"exit status {_WARM[0].returncode}"


# The longest files first, so that on two workers they run beside the rest, not after it.
FIRST = ("test_soak.py", "test_tutorials.py", "test_launchers.py", "test_app.py",
         "test_embeddings.py", "test_faults.py", "test_bad_input.py")


def pytest_collection_modifyitems(items):
    def rank(item):
        name = item.path.name
        return FIRST.index(name) if name in FIRST else len(FIRST)
    items.sort(key=rank)                 # stable: each file keeps its own order


def pytest_sessionfinish(session):
    # an xdist worker hands its counts to the controller, which prints them all
    if hasattr(session.config, "workeroutput"):
        session.config.workeroutput["tally"] = dict(_TALLY)
    elif session.exitstatus == 0 and _whole_run(session.config):
        # docs/reliability.md's counts: this run's (tests/counts.py)
        differs = counts.check(dict(_TALLY), write=bool(os.environ.get("EMBEDRL_WRITE_COUNTS")))
        if differs:
            print("\ndocs/reliability.md's counts are not this run's (EMBEDRL_WRITE_COUNTS=1 "
                  "make test writes them):\n" + "\n".join(differs))
            session.exitstatus = 1


def _whole_run(config) -> bool:
    """Every test at the default budget: no paths, -k, -m, --deselect or --lf."""
    return (config.args_source == pytest.Config.ArgsSource.TESTPATHS
            and not config.option.keyword and not config.option.markexpr
            and not config.getoption("deselect", None) and not config.getoption("lf", False)
            and budget.EXAMPLES == budget.DEFAULT)


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error):
    _TALLY.update(getattr(node, "workeroutput", {}).get("tally", {}))


def pytest_terminal_summary(terminalreporter):
    failed = _warming_failed()
    if failed:
        terminalreporter.write_line(f"warming numba's cache failed: {failed}")
    if _TALLY:
        terminalreporter.section("reliability: generated cases and faults survived")
        for key, count in sorted(_TALLY.items()):
            terminalreporter.write_line(f"{count:>9,}  {key}")
