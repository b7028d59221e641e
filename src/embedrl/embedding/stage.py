"""Stages 1 and 2 of a run: the collected readings and the fitted embedding, from the parts
of a run spec (``evolution/spec.py``: ``RunSpec.fitted_embedding`` calls these)."""

from __future__ import annotations

from collections.abc import Mapping

import torch

from embedrl.embedding.base import Embedding
from embedrl.embedding.collect import collect_readings, readings_for
from embedrl.embedding.fitted import fit_cached
from embedrl.embedding.registry import instantiate
from embedrl.sim.physics import Physics


def build_embedding(node: Mapping, source: str) -> Embedding:
    """The ``embedding`` group (``_target_`` and its parameters, resolved) instantiated, not
    fitted; ``source`` names it in error messages (``embedding=isomap``)."""
    return instantiate(dict(node), source)


def fitted_embedding(*, embedding: Mapping, collect: Mapping, physics: Physics, sensors: int,
                     source: str) -> tuple[Embedding, torch.Tensor]:
    """(the embedding fitted on the chosen readings of ``sensors`` sonars, those readings
    [n_d, sensors]), both through the cache: the same parts give the same fit."""
    readings = readings_for(collect_readings(collect, physics), int(sensors))
    return fit_cached(build_embedding(embedding, source), readings), readings
