import os
import sys
import tempfile
from pathlib import Path

import pytest
import torch

sys.path.insert(0, str(Path(__file__).parent))  # tests/reference.py

# Tests never touch the repository's cache (or a user's): one fresh cache per session,
# inherited by the subprocesses that tests start.
os.environ["EMBEDRL_CACHE"] = tempfile.mkdtemp(prefix="embedrl-test-cache-")
os.environ.pop("EMBEDRL_PLUGIN_PATH", None)


@pytest.fixture(autouse=True)
def _deterministic():
    torch.manual_seed(0)
    yield
