"""Names of conditions (a run folder's name, the paper's legends) and the paper's grid
(Table I): what the configs' folder names are made of, beside ``config.py``.

Importing it registers the configs' resolvers: ``${method:...}`` (a run folder's name) and
``${digest:...}``; ``embedrl/__init__.py`` imports it, so any use of the package has them,
and the app, the reports and the rebuild of a folder all read names from here."""

from __future__ import annotations

import hashlib

from omegaconf import OmegaConf

from embedrl.config import off_as_string
from embedrl.sim.faults import Faults
from embedrl.sim.generate import world_name

LABELS = {"identity": "IBP", "isomap": "Isomap", "kpca": "KernelPCA", "umap": "UMAP",
          "autoencoder": "Autoencoder"}

# Table I: no reduction with 72, 24, 12, 6, 4 (SPEC adds 3) sensors; Isomap and Kernel PCA
# from 72, 24, 12, 6 sensors to 10, 5, 2 dims, except 6 sensors to 10 dims.
PAPER_SENSORS_IBP = (72, 24, 12, 6, 4, 3)
PAPER_SENSORS_REDUCED = (72, 24, 12, 6)
PAPER_DIMS = (10, 5, 2)


def method_name(embedding: str, sensors: int, dim: int, policy: str = "ibp", k=0,
                online: str = "off", fault: str = "none", p=0.0, fault_k=None,
                sigma=0.0, projection: str = "line", optimizer: str = "cma",
                collection: int = 0, collection_sensors: int = 72) -> str:
    """``IBP.72``, ``Isomap.24.2``, ``KernelPCA.12.5``, ``Alloc.4`` (evolved sensor
    allocation: no embedding), ``Isomap.72.2+align`` (refitted online),
    ``Isomap.72.2+noise0.05`` (evolved under sonar faults), ``Autoencoder.72.2+native``
    (the embedding's own out-of-sample map), ``IBP.72+pgpe`` (an optimizer other than the
    paper's CMA-ES), ``Isomap.72.2+collect3`` (a reduction fitted to the readings of
    ``collect.seed=3``; the raw readings' IBP and an allocation use no collection),
    ``Isomap.72.2+of360`` (fitted to every 5th sonar of a 360-sonar collection,
    ``collect.sensors=360``; ``Isomap.360.2`` needs no suffix); a plugin keeps its own name."""
    if policy == "allocation":
        name = f"Alloc.{k}"
    elif embedding == "identity":
        name = f"IBP.{sensors}"
    else:
        name = f"{LABELS.get(embedding, embedding)}.{sensors}.{dim}"
    if projection == "native" and policy != "allocation" and embedding != "identity":
        name = f"{name}+native"
    if off_as_string(online) != "off":
        name = f"{name}+{online}"
    if optimizer != "cma":
        name = f"{name}+{optimizer}"
    if str(collection) not in ("0", "None") and policy != "allocation" \
            and embedding != "identity":
        name = f"{name}+collect{collection}"
    if str(collection_sensors) not in ("72", "None", str(sensors)) \
            and policy != "allocation" and embedding != "identity":
        name = f"{name}+of{collection_sensors}"
    return name + fault_legend(fault, p, fault_k, sigma)


def fault_legend(kind: str, p, k, sigma) -> str:
    """+noise0.05, +dead0.1, +deadk3 (exactly k sonars), +dropout0.05; none: nothing."""
    try:
        return Faults(str(kind), float(p), None if k in (None, "None") else int(k),
                      float(sigma)).legend()
    except (ValueError, TypeError):
        return f"+{kind}"             # a bad value: validate() names it before any run


def is_condition(embedding: str, sensors, dim) -> bool:
    """A reduction cannot have more dims than sensors; identity ignores dim."""
    return embedding == "identity" or not (isinstance(sensors, int) and isinstance(dim, int)
                                           and dim > sensors)


def in_paper_grid(embedding: str, sensors: int, dim: int) -> bool:
    if embedding == "identity":
        return sensors in PAPER_SENSORS_IBP and dim == PAPER_DIMS[-1]  # one job per count
    return sensors in PAPER_SENSORS_REDUCED and dim in PAPER_DIMS and (sensors, dim) != (6, 10)


def _register_resolvers() -> None:
    OmegaConf.register_new_resolver(
        "digest", lambda text: hashlib.sha1(str(text).encode()).hexdigest()[:8], replace=True)
    OmegaConf.register_new_resolver(
        "method", lambda e, s, d, policy="ibp", k=0, online="off", fault="none", p=0, fk=None,
        sigma=0, projection="line", optimizer="cma", collection=0, full=72: method_name(
            str(e), _as_int(s), _as_int(d), str(policy), k, str(online), fault, p, fk, sigma,
            str(projection), str(optimizer), collection, full),
        replace=True)
    OmegaConf.register_new_resolver(
        "world_name", lambda o, s, k=0: _world_name(o, s, k), replace=True)
    OmegaConf.register_new_resolver("arena_folder", _arena_folder, replace=True)


def _as_int(value):
    """An int where ``value`` is one; a bad ``sensors`` or ``dim`` as it is (validate names
    it, before any run: resolving a config to check it must not fail first)."""
    try:
        return int(value)
    except (TypeError, ValueError):
        return value


def _world_name(obstacles, seed, per_generation) -> str:
    return world_name(obstacles, seed, per_generation)


def _arena_folder(*, _root_) -> str:
    """A run folder's arena part: the arena's ``folder`` where it has one (a generated world:
    its blocks and seed), else the option chosen (``arena=one_obstacle``).  No argument: a
    nested interpolation is no valid command-line override (``hydra.sweep.subdir=...``)."""
    arena = _root_.get("arena")
    folder = arena.get("folder") if arena is not None else None
    if folder:
        return str(folder)
    choice = OmegaConf.select(_root_, "hydra.runtime.choices.arena", default=None)
    if choice is None:
        # lazy: hydra, loaded only here
        from hydra.core.hydra_config import HydraConfig
        choice = HydraConfig.get().runtime.choices.arena
    return str(choice)


_register_resolvers()
