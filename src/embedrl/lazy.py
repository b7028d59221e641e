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
