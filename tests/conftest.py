import collections
import os
import sys
import tempfile
from pathlib import Path

import pytest
import torch
from hypothesis import HealthCheck, settings

sys.path.insert(0, str(Path(__file__).parent))  # tests/reference.py

# Tests never touch the repository's cache (or a user's): one fresh cache per session,
# inherited by the subprocesses that tests start.
os.environ["EMBEDRL_CACHE"] = tempfile.mkdtemp(prefix="embedrl-test-cache-")
os.environ.pop("EMBEDRL_PLUGIN_PATH", None)

# Generated cases are the same on every run (derandomized, no example database), bounded
# in number and not timed: CI's count of cases is the same each time.
settings.register_profile("ci", derandomize=True, database=None, deadline=None,
                          max_examples=int(os.environ.get("EMBEDRL_EXAMPLES", 20)),
                          suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.filter_too_much])
settings.load_profile("ci")

_TALLY: collections.Counter = collections.Counter()


@pytest.fixture(autouse=True)
def _deterministic():
    torch.manual_seed(0)
    yield


@pytest.fixture(scope="session")
def tally():
    """Counts of generated cases and faults survived, printed at the end of the run."""
    return _TALLY


def pytest_terminal_summary(terminalreporter):
    if _TALLY:
        terminalreporter.section("reliability: generated cases and faults survived")
        for key, count in sorted(_TALLY.items()):
            terminalreporter.write_line(f"{count:>9,}  {key}")
