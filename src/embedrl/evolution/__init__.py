"""Evolution of IBP genomes (CMA-ES and the other optimizers of ``es``), evaluated in the
batched simulator.

The names load on first use: ``evolution.validate`` (which a bad command line reaches
first) then does not wait for torch's and pycma's imports to fail fast."""

import importlib

_NAMES = {"Evaluation": "embedrl.evolution.evaluate", "evaluate": "embedrl.evolution.evaluate",
          "Result": "embedrl.evolution.loop", "evolve": "embedrl.evolution.loop"}

__all__ = sorted(_NAMES)


def __getattr__(name):
    if name in _NAMES:
        return getattr(importlib.import_module(_NAMES[name]), name)
    raise AttributeError(f"module 'embedrl.evolution' has no attribute {name!r}")
