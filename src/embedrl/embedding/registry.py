"""One registry for every embedding, built-in or plugin: a plain dict from name to where
its config lives, filled from the configs' YAML files and installed entry points."""

from __future__ import annotations

from pathlib import Path

from embedrl.config import read_yaml_config
from embedrl.embedding.base import Embedding
from embedrl.embedding.plugins import PluginError, activate, config_files, entry_point_classes

# Registered in code (notebooks, tests): name -> Embedding subclass.
_CLASSES: dict[str, type[Embedding]] = {}


def register(name: str, cls: type[Embedding]) -> type[Embedding]:
    """Register an ``Embedding`` subclass under ``name`` from Python code."""
    if not (isinstance(cls, type) and issubclass(cls, Embedding)):
        raise PluginError(f"register({name!r}, {cls!r}): not a subclass of "
                          "embedrl.embedding.Embedding")
    _CLASSES[name] = cls
    return cls


def available() -> dict[str, str]:
    """name -> where it comes from (a YAML path, an entry point, or 'python')."""
    out = {name: str(path) for name, path in config_files().items()}
    for name, ep in entry_point_classes().items():
        out.setdefault(name, f"entry point {ep.value}")
    for name in _CLASSES:
        out.setdefault(name, "python")
    return dict(sorted(out.items()))


def config_of(name: str) -> dict:
    """The config of a registered embedding: its YAML's keys (``_target_`` and parameters)."""
    files = config_files()
    if name in files:
        return load_config(files[name])
    eps = entry_point_classes()
    if name in eps:
        return {"_target_": eps[name].value.replace(":", ".")}
    if name in _CLASSES:
        cls = _CLASSES[name]
        return {"_target_": f"{cls.__module__}.{cls.__qualname__}"}
    raise PluginError(f"unknown embedding {name!r}: expected one of {', '.join(available())}")


def load_config(path: Path) -> dict:
    try:
        cfg = read_yaml_config(path)
    except Exception as exc:  # yaml's and omegaconf's errors alike
        raise PluginError(f"embedding config {path}: broken YAML ({_short(exc)})") from None
    if not isinstance(cfg, dict) or "_target_" not in cfg:
        raise PluginError(f"embedding config {path}: needs a '_target_: module.Class' key")
    return cfg


def make_embedding(name: str, dim: int | None = 2, **params) -> Embedding:
    """Build a registered embedding (plugins included), unfitted.

    ``make_embedding("isomap", dim=2, n_neighbors=12)``.  Parameters override the YAML's."""
    cfg = config_of(name)
    source = available().get(name, name)
    return instantiate(cfg, source, dim=dim, **params)


def instantiate(cfg: dict, source: str, **overrides) -> Embedding:
    """Instantiate an embedding config; the errors name ``source`` (the plugin's file)."""
    # lazy: hydra, loaded only here
    from hydra.utils import get_class

    activate()  # plugin modules importable, whichever way the config was found
    cfg = {k: v for k, v in dict(cfg).items() if not _is_interpolation(v)}
    cfg.update({k: v for k, v in overrides.items() if v is not None or k not in cfg})
    target = cfg.pop("_target_")
    try:
        cls = get_class(target)
    except Exception as exc:
        raise PluginError(f"embedding config {source}: cannot import _target_ {target!r} "
                          f"({_short(exc)})") from None
    if not (isinstance(cls, type) and issubclass(cls, Embedding)):
        raise PluginError(f"embedding config {source}: _target_ {target!r} is not a subclass "
                          "of embedrl.embedding.Embedding")
    try:
        return cls(**cfg)
    except TypeError as exc:
        raise PluginError(f"embedding config {source}: {_short(exc)}") from None


def _is_interpolation(value) -> bool:
    return isinstance(value, str) and value.startswith("${")


def _short(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__
