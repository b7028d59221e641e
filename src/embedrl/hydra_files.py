"""Hydra's config files, each read and parsed once a process.

A compose (``config.compose``, the app's start, each job a sweep composes) reads and parses
every file of its defaults list again, some 20 YAML files, and first deep-copies Hydra's
config repository, its whole ConfigStore with it: 0.13 s a compose.  A process composes
often: the app three times before its job runs, a sweep's parent every job twice, a test
worker hundreds of configs (a fifth of the suite's CPU went there).  Here, after
``install()``:

- a file's loaded config is kept, keyed by its path, size and modification time, and each
  load gets a deep copy of it (Hydra mutates what it loads): an edited file is read again;
- the structured-config source's copy shares the ConfigStore instead of copying it
  (``ConfigStore.load`` deep-copies every node it gives out).

The configs composed are Hydra's own, key for key (``tests/test_config_files.py``
composes every option of every group both ways); inside ``read_each_time()`` Hydra's own
loaders run, as without this module.
Written by hand because Hydra 1.3 keeps its cache (``CachingConfigRepository``) for one
compose only; it patches Hydra's private loaders, and where a release moves them nothing is
patched and composes run as before.
"""

from __future__ import annotations

import contextlib
import copy
import os
import pathlib

_ORIGINAL: dict = {}       # (class, attribute) -> what install() replaced
_LOADED: dict = {}         # (source, config file, size, mtime) -> its ConfigResult, never lent
_HELD_OFF: list = []       # inside read_each_time(): install() does nothing


def install() -> None:
    """Patch Hydra's loaders (once a process; idempotent)."""
    if _ORIGINAL or _HELD_OFF:
        return
    try:
        # lazy: Hydra, loaded by the first compose (a command's --help composes nothing)
        from hydra._internal.core_plugins.file_config_source import FileConfigSource
        from hydra._internal.core_plugins.importlib_resources_config_source import (
            ImportlibResourcesConfigSource,
        )
        from hydra._internal.core_plugins.structured_config_source import (
            StructuredConfigSource,
        )
    except ImportError:     # a Hydra whose loaders moved: composes as Hydra makes them
        return
    for source in (FileConfigSource, ImportlibResourcesConfigSource):
        _ORIGINAL[source, "load_config"] = source.__dict__["load_config"]
        source.load_config = _loaded_once(source.__dict__["load_config"])
    _ORIGINAL[StructuredConfigSource, "__deepcopy__"] = \
        StructuredConfigSource.__dict__.get("__deepcopy__")
    StructuredConfigSource.__deepcopy__ = _sharing_the_store


@contextlib.contextmanager
def read_each_time():
    """Hydra's own loaders inside the block (the reference a test or a benchmark compares
    with): every file read and parsed at every compose; installed again after it."""
    was_installed = bool(_ORIGINAL)
    for (cls, name), original in _ORIGINAL.items():
        if original is None:
            delattr(cls, name)
        else:
            setattr(cls, name, original)
    _ORIGINAL.clear()
    _HELD_OFF.append(True)
    try:
        yield
    finally:
        _HELD_OFF.pop()
        if was_installed:
            install()


def _file_of(source, config_path: str) -> pathlib.Path | None:
    """The file on disk that ``source`` loads for ``config_path`` (None: none, or one
    inside a zip, which is read each time)."""
    name = source._normalize_file_name(config_path)
    if source.scheme() == "file":
        return pathlib.Path(os.path.realpath(os.path.join(source.path, name)))
    # lazy: importlib.resources, as Hydra's pkg:// source finds its files
    from importlib import resources
    try:
        found = resources.files(source.path).joinpath(name)
    except (ModuleNotFoundError, TypeError, ValueError):
        return None
    return found if isinstance(found, pathlib.Path) else None


def _loaded_once(load_config):
    def load(self, config_path: str):
        path = _file_of(self, config_path)
        try:
            stat = path.stat() if path is not None else None
        except OSError:
            stat = None
        if stat is None:                    # Hydra says what is missing
            return load_config(self, config_path)
        key = (type(self), self.provider, self.path, str(path), stat.st_size, stat.st_mtime_ns)
        if key not in _LOADED:
            _LOADED[key] = load_config(self, config_path)
        kept = _LOADED[key]
        fresh = copy.copy(kept)
        fresh.config, fresh.header = copy.deepcopy(kept.config), dict(kept.header)
        return fresh
    load.__wrapped__ = load_config
    return load


def _sharing_the_store(self, memo):
    fresh = object.__new__(type(self))
    fresh.__dict__.update({name: value if name == "store" else copy.deepcopy(value, memo)
                           for name, value in self.__dict__.items()})
    return fresh
