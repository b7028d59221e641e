"""A composed config checked before any work starts: the top-level keys here, each group by
the component that defines it.  A bad value is a UserError that names it (one line, exit
status 2, no traceback).

The command line is checked before torch or numba load (a bad value's line comes at once):
the checks that need neither run first, and the modules they import are plain Python
(``sim/physics.py``, ``sim/arena_file.py``, ``sim/faults.py``, ``sim/generate.py``, the
``es`` registry, ``engine.py``, ``loggers.py``).  What needs the embedding's class comes last:
its parameters, the readings it is fitted on, ``online`` and which loop ``engine`` takes.
The ``collect`` and ``online`` groups are checked here rather than beside their code, whose
modules load torch.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

from embedrl import portable
from embedrl.config import (
    UserError,
    check_integer,
    check_number,
    embedding_name,
    off_as_string,
    plain_config,
)
from embedrl.embedding.identity import Identity
from embedrl.embedding.registry import instantiate
from embedrl.evolution.engine import Engine, choose_loop
from embedrl.evolution.loggers import check_logger
from embedrl.evolution.optimizers import make_optimizer
from embedrl.policy import check_policy
from embedrl.sim.arena_file import ArenaError, check_arena, read_arena_file
from embedrl.sim.faults import faults_of
from embedrl.sim.generate import WorldSpec
from embedrl.sim.physics import N_SENSORS_FULL, Physics, check_sensors

ONLINE_MODES = ("off", "align", "raw")


def validate(cfg: Mapping, embedding: str | None = None, *, process: bool = True) -> None:
    """``cfg``: a composed config, or one as plain dicts (a folder's); ``embedding``: the
    chosen option (default: Hydra's choice; identity ignores ``dim``: it keeps every
    sensor); ``process``: check this process's mode too (``portable``: a run's, not a
    folder read back's)."""
    embedding = embedding or embedding_name(cfg)
    cfg = plain_config(cfg)
    check_without_torch(cfg, embedding, process=process)
    check_embedding_groups(cfg, embedding)


def check_without_torch(cfg: Mapping, embedding: str, *, process: bool = True) -> None:
    """Every check that needs neither torch nor the embedding's class (a sweep's command
    line runs these for every job first, then ``check_embedding_groups``); ``cfg`` as plain
    dicts (``config.plain_config``)."""
    # collect.sensors is checked here, not with collect: sensors is checked against it
    full = (cfg.get("collect") or {}).get("sensors", N_SENSORS_FULL)
    check_integer("collect.sensors", full, low=1)
    sensors = cfg.get("sensors")
    check_sensors(sensors, full, None if full == N_SENSORS_FULL else "collect.sensors")
    dim = cfg.get("dim")
    top = full if embedding == "identity" else sensors
    if isinstance(dim, bool) or not isinstance(dim, int) or not 1 <= dim <= top:
        raise UserError(f"dim = {dim!r}: expected an integer from 1 to sensors = {sensors}")
    for key in ("runs", "max_evals"):
        if key in cfg:
            check_integer(key, cfg.get(key))
    if "seed" in cfg:
        check_integer("seed", cfg.get("seed"), low=0)
    for key in ("paper_grid", "portable"):
        if not isinstance(cfg.get(key, False), bool):
            raise UserError(f"{key} = {cfg.get(key)!r}: expected true or false")
    # a config that has the key (the app's; rl's has none) asks for this process's mode
    refused = portable.check(cfg["portable"]) if process and "portable" in cfg else None
    if refused:
        raise UserError(refused)
    _check_device(str(cfg.get("device", "cpu")))
    _check_plain_groups(cfg, sensors)


def _check_device(device: str) -> None:
    if not re.fullmatch(r"(cpu|cuda)(:\d+)?", device):
        raise UserError(f"device = {device!r}: expected cpu or cuda (cuda:N)")
    if device.startswith("cuda"):
        # lazy: torch, only where CUDA is asked for: a CPU command line is checked without it
        import torch
        if not torch.cuda.is_available():
            raise UserError(f"device = {device!r}: CUDA is not available here; use device=cpu")


def _check_plain_groups(cfg: Mapping, sensors: int) -> None:
    """The groups whose checks need neither torch nor an embedding."""
    if "sim" in cfg:
        try:
            Physics(**cfg["sim"])
        except TypeError as exc:
            raise UserError(f"sim: {exc}") from None
    if "arena" in cfg and "obstacles" in cfg["arena"]:   # a generated world: its keys, no draw
        WorldSpec.from_dict(dict(cfg["arena"]))
    allocation = _allocation(cfg)
    if "es" in cfg:
        make_optimizer(cfg["es"])                    # no work: checks its keys
    if "collect" in cfg:
        _check_collect(cfg["collect"])
    if "faults" in cfg:
        faults_of(cfg).check_sensors(int(cfg["policy"]["k"]) if allocation else sensors)
    if "logger" in cfg:
        check_logger(cfg["logger"])
    if "online" in cfg:
        _check_online_keys(cfg)
    if "engine" in cfg:
        engine = Engine.from_config(cfg["engine"])
        if "sim" in cfg:
            engine.fire_margin(float(cfg["sim"]["max_range"]))


def _allocation(cfg: Mapping) -> bool:
    return check_policy(cfg["policy"]) == "allocation" if "policy" in cfg else False


def check_embedding_groups(cfg: Mapping, embedding: str) -> None:
    """The embedding built (no fit), its parameters against the sensors and the readings it
    will be fitted on, ``online`` against it, and the loop ``engine`` takes for it; after
    ``check_without_torch`` (which this trusts), on the same plain config."""
    sensors, allocation = cfg.get("sensors"), _allocation(cfg)
    engine = Engine.from_config(cfg["engine"]) if "engine" in cfg else None
    emb = None
    if "embedding" in cfg and not allocation:     # an allocation reads raw readings
        # the embedding's module, and its backend with it (scikit-learn, the autoencoder's
        # torch), loads here: after everything plain is checked
        emb = instantiate(dict(cfg["embedding"]), f"embedding={embedding}")
        emb._check_params(sensors)
        if "collect" in cfg:
            emb.check_readings(int(cfg["collect"]["n_d"]), "collect.n_d")
    if "online" in cfg and online_mode(cfg) != "off":
        mode = online_mode(cfg)
        if emb is None or isinstance(emb, Identity):
            raise UserError(f"online={mode} refits an embedding: use it with isomap, kpca or "
                            "a plugin, not with identity or policy=allocation")
        if emb.projection != "line":
            raise UserError(f"online={mode} needs embedding.projection=line (the alignment "
                            "moves the training images that the line projection uses)")
    if engine is not None and (emb is not None or allocation):
        choose_loop(engine, emb, cfg.get("device", "cpu"))


def online_mode(cfg) -> str:
    """``online.mode``: off (also when absent, and where YAML read a bare off as False),
    align or raw."""
    return off_as_string(cfg["online"].get("mode", "off") if "online" in cfg else "off")


def _check_online_keys(cfg: Mapping) -> None:
    o = cfg["online"]
    mode = online_mode(cfg)
    if mode not in ONLINE_MODES:
        raise UserError(f"online.mode = {mode!r}: expected one of {', '.join(ONLINE_MODES)} "
                        "(choose with online=off, online=align or online=raw)")
    if mode == "off":
        return
    every, fresh = o.get("every"), o.get("fresh")
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise UserError(f"online.every = {every!r}: expected an integer >= 1 (generations "
                        "between refits)")
    n_d = cfg["collect"]["n_d"] if "collect" in cfg else None
    top = (n_d - 2) if isinstance(n_d, int) else None
    if isinstance(fresh, bool) or not isinstance(fresh, int) or fresh < 1 \
            or (top is not None and fresh > top):
        raise UserError(f"online.fresh = {fresh!r}: expected an integer from 1 to "
                        f"collect.n_d - 2 = {top} (readings replaced at each refit)")


def _check_collect(c) -> None:
    """The ``collect`` group (``collect.sensors`` with ``sensors``, above)."""
    for key in ("robots", "pool", "n_d"):
        check_integer(f"collect.{key}", c.get(key), low=2 if key == "n_d" else 1)
    if c["n_d"] > c["pool"]:
        raise UserError(f"collect.n_d = {c['n_d']} is more than collect.pool = {c['pool']}")
    check_number("collect.hold_min", c.get("hold_min"), low=0, what=" (seconds)")
    check_number("collect.hold_max", c.get("hold_max"), low=c["hold_min"], open_low=False,
                 what=" (seconds, at least collect.hold_min)")
    check_integer("collect.seed", c.get("seed"), low=0)
    try:
        path, data = read_arena_file(str(c.get("arena")))
        if isinstance(data, dict) and "defaults" in data:     # composed by Hydra at use
            return
        if isinstance(data, dict) and "rects" not in data and "obstacles" in data:
            WorldSpec.from_dict({k: v for k, v in data.items() if k not in ("name", "folder")})
        else:
            check_arena(data, str(path))
    except ArenaError as exc:
        raise UserError(f"collect.arena: {exc}") from None
