"""CMA-ES over IBP genomes, evaluated in the batched simulator."""

from embedrl.evolution.evaluate import Evaluation, evaluate
from embedrl.evolution.loop import Result, evolve

__all__ = ["Evaluation", "Result", "evaluate", "evolve"]
