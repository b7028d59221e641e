"""numba's on-disk cache, keyed by every source file the kernels compile from.

``cache=True`` alone reuses a function's machine code until *its own* file changes (numba
issue 1833; numba's docs list it among the cache's limits), but ``kernels.step_block`` and
``scan_block`` inline helpers from ``robot.py``, ``laps.py``, ``search.py``,
``incremental.py``, ``faults.py`` and ``sim/fault_draws.py``, and numba freezes the module
constants they read: an edit there would run the old code, silently, until ``__pycache__``
was deleted.  Here the stamp a cached kernel is checked against is a digest of all those
files, so an edit to any of them recompiles every kernel of the package (one or two minutes, once).

Every module that defines a kernel imports this one before its first ``@numba.njit``: the
locators below go first in numba's list, and serve only the package's own files (anything
else, umap-learn's kernels say, is cached as numba does it).  ``kernel_sources()``: the
files of the digest, each module that compiles a kernel and the package's modules it imports.
(numba's locator list is not public API: where a numba release moves it, ``register``
warns that an edited helper needs ``__pycache__`` deleted, as before.)
"""

from __future__ import annotations

import ast
import functools
import hashlib
import re
import warnings
from pathlib import Path

from numba.core import caching

PACKAGE = Path(__file__).resolve().parent


def _compiles_kernels(text: str) -> bool:
    return re.search(r"^\s*@numba\.(njit|jit)\b", text, re.MULTILINE) is not None


def _imported_modules(path: Path) -> set[Path]:
    """The package's own files that ``path`` imports by name (``from embedrl.x import y``,
    ``import embedrl.x``), at any depth of the file."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            if name == "embedrl" or not name.startswith("embedrl."):
                continue
            base = PACKAGE.joinpath(*name.split(".")[1:])
            for candidate in (base.with_suffix(".py"), base / "__init__.py"):
                if candidate.is_file():
                    found.add(candidate)
    return found


@functools.lru_cache(maxsize=1)
def kernel_sources() -> tuple[Path, ...]:
    """Every module of the package that compiles a kernel, and the package's modules each
    of them imports (a helper it inlines, a constant it freezes)."""
    compiling = {p for p in PACKAGE.rglob("*.py") if _compiles_kernels(p.read_text())}
    sources = set(compiling)
    for path in compiling:
        sources |= _imported_modules(path)
    return tuple(sorted(sources))


@functools.lru_cache(maxsize=1)
def sources_digest() -> str:
    digest = hashlib.sha256()
    for path in kernel_sources():
        digest.update(str(path.relative_to(PACKAGE)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def _ours(py_file: str) -> bool:
    try:
        return Path(py_file).resolve().is_relative_to(PACKAGE)
    except OSError:
        return False


class _KeyedBySources:
    """A locator's stamp with the digest of every kernel source beside its own file's."""

    def get_source_stamp(self):
        return (super().get_source_stamp(), sources_digest())

    @classmethod
    def from_function(cls, py_func, py_file):
        return super().from_function(py_func, py_file) if _ours(py_file) else None


class KeyedUserProvidedLocator(_KeyedBySources, caching.UserProvidedCacheLocator):
    """NUMBA_CACHE_DIR, where it is set."""


class KeyedInTreeLocator(_KeyedBySources, caching.InTreeCacheLocator):
    """The package's ``__pycache__``."""


def register() -> None:
    """Put the keyed locators first in numba's list (once per process)."""
    locators = getattr(caching.CacheImpl, "_locator_classes", None)
    if not isinstance(locators, list):
        warnings.warn("numba's cache locators moved: a cached kernel is not recompiled after "
                      "an edit of a helper it inlines; delete __pycache__ after such an edit",
                      stacklevel=2)
    elif KeyedInTreeLocator not in locators:
        locators[:0] = [KeyedUserProvidedLocator, KeyedInTreeLocator]


register()
