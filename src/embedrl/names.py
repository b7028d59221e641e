"""Names of conditions (a run folder's name, the paper's legends) and the paper's grid
(Table I): what the configs' folder names are made of, beside ``config.py``.

Importing it registers the configs' resolvers: ``${method:...}`` (a run folder's name) and
``${digest:...}``; ``embedrl/__init__.py`` imports it, so any use of the package has them,
and the app, the reports and the rebuild of a folder all read names from here."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, replace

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


LEARNER_PREFIXES = ("PPO.", "SB3PPO.")     # python -m embedrl.rl's methods (rl.name)
# variants that say which readings a reduction was fitted to, not how it runs: a reduction
# with only these reduces the raw readings of the same sonars
DATA_VARIANTS = ("collect", "of")


# how a condition is paired with another for a contrast (MethodId.against)
PAIRINGS = ("raw", "base")


@dataclass(frozen=True)
class MethodId:
    """A condition's identity, as its folder and every report name it: ``family.count`` (an
    IBP over ``count`` raw sonars, or ``Alloc.k``) or ``family.count.dim`` (a reduction),
    then its ``variants`` in order (``+native``, ``+align``, ``+pgpe``, ``+collect3``,
    ``+of360``, ``+noise0.05``), a learner's prefix (``PPO.``) and a label's tag
    (``Isomap.12.2 [default]``: two jobs of one name told apart).  ``str`` gives the name
    back; ``parse`` reads one; ``base`` is the condition it varies, ``raw`` the IBP over the
    readings it reduces."""
    family: str
    count: int
    dim: int | None = None
    variants: tuple[str, ...] = ()
    learner: str = ""
    tag: str = ""

    @classmethod
    def parse(cls, text: str) -> MethodId:
        """``Isomap.72.2+align`` -> MethodId("Isomap", 72, 2, ("align",)); a ValueError
        where ``text`` is not a condition's name."""
        name, _, tag = str(text).partition(" [")
        learner = next((p for p in LEARNER_PREFIXES if name.startswith(p)), "")
        head, *variants = name[len(learner):].split("+")
        parts = head.split(".")
        try:
            if len(parts) == 2:
                return cls(parts[0], int(parts[1]), None, tuple(variants), learner,
                           tag.removesuffix("]"))
            return cls(".".join(parts[:-2]), int(parts[-2]), int(parts[-1]), tuple(variants),
                       learner, tag.removesuffix("]"))
        except (ValueError, IndexError):
            raise ValueError(f"{text!r} is not a condition's name (IBP.72, Isomap.24.2, "
                             "Isomap.72.2+align)") from None

    def __str__(self) -> str:
        head = f"{self.family}.{self.count}" + ("" if self.dim is None else f".{self.dim}")
        name = self.learner + "+".join((head, *self.variants))
        return f"{name} [{self.tag}]" if self.tag else name

    @property
    def base(self) -> MethodId:
        """The condition this one varies (``Isomap.72.2`` of ``Isomap.72.2+align``)."""
        return replace(self, variants=(), tag="")

    @property
    def raw(self) -> MethodId | None:
        """The IBP over the sonars this reduction reduces (``IBP.120`` of
        ``Isomap.120.2+of360``); None for an IBP, an allocation or a learner's run."""
        if self.dim is None or self.learner:
            return None
        return MethodId("IBP", self.count)

    def against(self, rule: str) -> MethodId | None:
        """The condition this one is contrasted with under a pairing ``rule`` (``PAIRINGS``),
        the one place the rules are written: ``raw``, the IBP over the sonars it reduces
        (``raw``); ``base``, the condition a variant varies (None for one that varies
        nothing)."""
        if rule == "raw":
            return self.raw
        if rule == "base":
            return self.base if self.variants else None
        raise ValueError(f"pairing rule {rule!r}: expected one of {', '.join(PAIRINGS)}")

    @property
    def plain(self) -> bool:
        """No variant but those of the readings it was fitted to (``+collect3``, ``+of360``)."""
        return all(v.startswith(DATA_VARIANTS) for v in self.variants)

    @property
    def native(self) -> bool:
        """A run of the embedding's own map (``+native``: ``projection=native``), not the
        paper's translation."""
        return "native" in self.variants

    def at_dim(self, dim: int) -> MethodId:
        """The same method and sonars reduced to ``dim`` dims (``Isomap.72.2`` of
        ``Isomap.72.10``)."""
        return replace(self, dim=dim)

    def without(self, variant: str) -> MethodId:
        """The same condition without ``variant`` (``Autoencoder.72.2`` of ``+native``)."""
        return replace(self, variants=tuple(v for v in self.variants if v != variant))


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
    reduces = policy != "allocation" and embedding != "identity"
    variants = []
    if projection == "native" and reduces:
        variants.append("native")
    if off_as_string(online) != "off":
        variants.append(str(online))
    if optimizer != "cma":
        variants.append(str(optimizer))
    if str(collection) not in ("0", "None") and reduces:
        variants.append(f"collect{collection}")
    if str(collection_sensors) not in ("72", "None", str(sensors)) and reduces:
        variants.append(f"of{collection_sensors}")
    if legend := fault_legend(fault, p, fault_k, sigma):
        variants.append(legend.removeprefix("+"))
    if policy == "allocation":
        return str(MethodId("Alloc", _count(k), None, tuple(variants)))
    if embedding == "identity":
        return str(MethodId("IBP", _count(sensors), None, tuple(variants)))
    return str(MethodId(LABELS.get(embedding, embedding), _count(sensors), _count(dim),
                        tuple(variants)))


def _count(value):
    # a bad sensors or dim is named by validate(), not here: the name keeps it as given
    try:
        return int(value)
    except (TypeError, ValueError):
        return value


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
