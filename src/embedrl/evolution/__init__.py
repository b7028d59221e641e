"""Evolution of IBP genomes (CMA-ES and the other optimizers of ``es``), evaluated in the
batched simulator.

The names load on first use: ``evolution.validate`` (which a bad command line reaches
first) then does not wait for torch's and pycma's imports to fail fast."""

from embedrl.lazy import exports

_NAMES = {"Evaluation": "embedrl.evolution.evaluate", "evaluate": "embedrl.evolution.evaluate",
          "Result": "embedrl.evolution.loop", "evolve": "embedrl.evolution.loop"}

__all__ = sorted(_NAMES)
__getattr__, __dir__ = exports(__name__, _NAMES)
