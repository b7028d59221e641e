"""A package's names loaded on first use (PEP 562), not with the package: ``embedrl.sim``,
``embedrl.embedding`` and ``embedrl.evolution`` export names whose modules load torch and
numba, and the command line is checked by their plain-Python modules before either loads;
and the heavy libraries' first load with Python's garbage collector paused."""

from __future__ import annotations

import contextlib
import gc
import importlib


def exports(package: str, names: dict[str, str]):
    """``(__getattr__, __dir__)`` for ``package``: each name of ``names`` imported from its
    module (``names[name]``) when first asked for."""
    def __getattr__(name: str):
        if name not in names:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(names[name]), name)

    def __dir__() -> list[str]:
        return sorted(names)

    return __getattr__, __dir__


class Module:
    """A module imported on its first attribute (``torch = lazy.module("torch")`` at the top
    of a module whose classes the command line builds to check their parameters: the check
    needs the class, not torch).  Each attribute is kept once read, so later reads cost what
    a module's do.  ``sys.modules`` holds the real module only once it is imported: a test
    asking whether a process loaded torch sees the truth."""

    def __init__(self, name: str):
        self.__dict__["_name"] = name

    def __getattr__(self, attr: str):
        value = getattr(importlib.import_module(self.__dict__["_name"]), attr)
        self.__dict__[attr] = value
        return value

    def __repr__(self) -> str:
        return f"<lazy module {self.__dict__['_name']!r}>"


def module(name: str) -> Module:
    """``name`` imported when first used (``Module``)."""
    return Module(name)


@contextlib.contextmanager
def collector_paused():
    """The block (a job's first import of torch, numba and matplotlib) run with Python's
    cyclic garbage collector paused, then one full collection and ``gc.freeze()``: what
    survived is left out of every later collection, and the collector runs again as before.

    A collection's full passes walk every object the process holds; while the libraries
    load, the heap grows by some 400,000 objects and Python walks it six to eight times
    over: a fifth of the CPU of a small job's process (``python -m embedrl.bench
    startup``).  Frozen objects are still freed when their last reference goes; only cycles
    among them are not looked for again.  Once a process has frozen its heap (here before,
    or by its own code), or runs with the collector off, the block runs as it is: the
    later loads are small, and what a process froze is its own choice."""
    if not gc.isenabled() or gc.get_freeze_count():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.collect()
        gc.freeze()
        gc.enable()
