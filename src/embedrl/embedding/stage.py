"""Stages 1 and 2 from a composed config: collected readings and the fitted embedding."""

from __future__ import annotations

from omegaconf import DictConfig, OmegaConf

from embedrl.config import embedding_name
from embedrl.embedding.base import Embedding
from embedrl.embedding.collect import collect_readings, readings_for
from embedrl.embedding.fitted import fit_cached
from embedrl.embedding.registry import instantiate
from embedrl.sim import Physics


def physics_of(cfg: DictConfig) -> Physics:
    return Physics(**OmegaConf.to_container(cfg.sim, resolve=True))


def build_embedding(cfg: DictConfig, source: str | None = None) -> Embedding:
    """The ``embedding`` group instantiated (its YAML's ``dim: ${dim}`` resolved);
    ``source`` names it in error messages (default: ``embedding=<option>``)."""
    node = OmegaConf.to_container(cfg.embedding, resolve=True)
    return instantiate(node, source or f"embedding={embedding_name(cfg)}")


def fitted_embedding(cfg: DictConfig, source: str | None = None):
    """(embedding fitted on the chosen readings of ``cfg.sensors`` sonars, those readings)."""
    readings = readings_for(collect_readings(cfg.collect, physics_of(cfg)), int(cfg.sensors))
    return fit_cached(build_embedding(cfg, source), readings), readings
