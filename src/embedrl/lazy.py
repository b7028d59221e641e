"""A package's names loaded on first use (PEP 562), not with the package: ``embedrl.sim``,
``embedrl.embedding`` and ``embedrl.evolution`` export names whose modules load torch and
numba, and the command line is checked by their plain-Python modules before either loads."""

from __future__ import annotations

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
