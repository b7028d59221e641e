"""Composing configs outside the Hydra app (render, report, tests) with Hydra's compose API."""

from __future__ import annotations

import hashlib
import sys
from collections.abc import Sequence

from omegaconf import DictConfig

from embedrl.paths import conf_dir


class UserError(Exception):
    """A mistake in what the user asked for: printed as one line, exit status 2, no traceback."""


def _register_resolvers() -> None:
    from omegaconf import OmegaConf

    from embedrl.app.names import method_name
    OmegaConf.register_new_resolver(
        "digest", lambda text: hashlib.sha1(str(text).encode()).hexdigest()[:8], replace=True)
    OmegaConf.register_new_resolver(
        "method", lambda e, s, d, policy="ibp", k=0, online="off", fault="none", p=0, fk=None,
        sigma=0: method_name(str(e), int(s), int(d), str(policy), k, str(online), fault, p, fk,
                             sigma),
        replace=True)


_register_resolvers()


def compose(overrides: Sequence[str] = (), keep_hydra: bool = False) -> DictConfig:
    """The app's config with ``overrides`` (``["arena=empty", "sensors=24"]``) applied.

    As inside the app, ``HydraConfig.get()`` then answers (the chosen options);
    ``keep_hydra`` keeps the ``hydra`` node (output folders) in the result."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.hydra_config import HydraConfig
    from hydra.errors import HydraException
    from omegaconf import open_dict
    from omegaconf.errors import OmegaConfBaseException

    try:
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = hydra_compose(config_name="config", overrides=list(overrides),
                                return_hydra_config=True)
    except (HydraException, OmegaConfBaseException) as exc:
        raise UserError(_first_line(exc)) from None
    HydraConfig.instance().set_config(cfg)
    if not keep_hydra:
        with open_dict(cfg):
            del cfg["hydra"]
    return cfg


def _first_line(exc: BaseException) -> str:
    """Hydra's errors span lines ("Could not find 'arena/x'" then the options): make one."""
    lines = [ln.strip() for ln in str(exc).strip().splitlines() if ln.strip()]
    if not lines:
        return type(exc).__name__
    heads = [i for i, ln in enumerate(lines) if ln.startswith("Available options")]
    if heads:
        options = []
        for ln in lines[heads[0] + 1:]:
            if ln.endswith(":") or ln.startswith("provider="):
                break
            options.append(ln)
        return f"{lines[0]}; accepted: {', '.join(options)}"
    return lines[0]


def validate(cfg: DictConfig, embedding: str | None = None) -> None:
    """Check the top-level keys before any work starts; a UserError names the bad value.

    ``embedding``: the chosen option; identity ignores ``dim`` (it keeps every sensor)."""
    from embedrl.sim.sonar import N_SENSORS_FULL, divisors

    def integer(key, low=1):
        value = cfg.get(key)
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise UserError(f"{key} = {value!r}: expected an integer >= {low}")
        return value

    sensors = cfg.get("sensors")
    if isinstance(sensors, bool) or not isinstance(sensors, int) or sensors < 1 \
            or N_SENSORS_FULL % sensors:
        raise UserError(f"sensors = {sensors!r}: expected a divisor of {N_SENSORS_FULL} "
                        f"({', '.join(map(str, divisors(N_SENSORS_FULL)))})")
    dim = cfg.get("dim")
    top = N_SENSORS_FULL if embedding == "identity" else sensors
    if isinstance(dim, bool) or not isinstance(dim, int) or not 1 <= dim <= top:
        raise UserError(f"dim = {dim!r}: expected an integer from 1 to sensors = {sensors}")
    for key in ("runs", "max_evals"):
        if key in cfg:
            integer(key)
    if "objective" in cfg:
        from embedrl.app.objective import OBJECTIVES
        if cfg.objective not in OBJECTIVES:
            raise UserError(f"objective = {cfg.objective!r}: expected one of "
                            f"{', '.join(OBJECTIVES)}")
    if "seed" in cfg:
        integer("seed", low=0)
    device = str(cfg.get("device", "cpu"))
    import torch
    try:
        dev = torch.device(device)
    except RuntimeError:
        raise UserError(f"device = {device!r}: expected cpu or cuda (cuda:N)") from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise UserError(f"device = {device!r}: CUDA is not available here; use device=cpu")
    if dev.type not in ("cpu", "cuda"):
        raise UserError(f"device = {device!r}: expected cpu or cuda (cuda:N)")
    _validate_groups(cfg, sensors)


def _validate_groups(cfg: DictConfig, sensors: int) -> None:
    """The component groups, each checked by the code that will use it."""
    from omegaconf import OmegaConf

    from embedrl.sim import Physics
    if "sim" in cfg:
        try:
            Physics(**OmegaConf.to_container(cfg.sim, resolve=True))
        except TypeError as exc:
            raise UserError(f"sim: {exc}") from None
    allocation = False
    if "policy" in cfg:
        n = cfg.policy.get("n_instances")
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise UserError(f"policy.n_instances = {n!r}: expected an integer >= 1")
        kind = cfg.policy.get("kind", "ibp")
        if kind not in ("ibp", "allocation"):
            raise UserError(f"policy.kind = {kind!r}: expected ibp or allocation "
                            "(choose with policy=ibp or policy=allocation)")
        if kind == "allocation":
            from embedrl.policy.allocation import Allocation
            Allocation(cfg.policy.get("k"), n)      # the one-line error for a bad k
            allocation = True
    if "es" in cfg:
        sigma0, popsize = cfg.es.get("sigma0"), cfg.es.get("popsize")
        if isinstance(sigma0, bool) or not isinstance(sigma0, int | float) or not sigma0 > 0:
            raise UserError(f"es.sigma0 = {sigma0!r}: expected a number > 0")
        if popsize is not None and (isinstance(popsize, bool) or not isinstance(popsize, int)
                                    or popsize < 2):
            raise UserError(f"es.popsize = {popsize!r}: expected null (pycma's default) or an "
                            "integer >= 2")
        if not isinstance(cfg.es.get("x0"), int | float) or isinstance(cfg.es.get("x0"), bool):
            raise UserError(f"es.x0 = {cfg.es.get('x0')!r}: expected a number")
    if "collect" in cfg:
        c = cfg.collect
        for key in ("robots", "pool", "n_d"):
            v = c.get(key)
            if isinstance(v, bool) or not isinstance(v, int) or v < (2 if key == "n_d" else 1):
                raise UserError(f"collect.{key} = {v!r}: expected a positive integer")
        if c.n_d > c.pool:
            raise UserError(f"collect.n_d = {c.n_d} is more than collect.pool = {c.pool}")
        if not 0 < c.hold_min <= c.hold_max:
            raise UserError(f"collect.hold_min = {c.hold_min}, hold_max = {c.hold_max}: "
                            "expected 0 < hold_min <= hold_max (seconds)")
    emb = None
    if "embedding" in cfg and not allocation:     # an allocation reads raw readings
        from embedrl.embedding.stage import build_embedding
        emb = build_embedding(cfg)          # no fit: checks the parameters only
        emb._check_params(sensors)
    if "online" in cfg:
        _validate_online(cfg, emb)
    if "faults" in cfg:
        faults_of(cfg).check_sensors(int(cfg.policy.k) if allocation else sensors)
    if "logger" in cfg:
        from embedrl.evolution.loggers import KINDS
        if str(cfg.logger.get("kind", "none")) not in KINDS:
            raise UserError(f"logger.kind = {cfg.logger.get('kind')!r}: expected one of "
                            f"{', '.join(KINDS)} (choose with logger=...)")
    if "engine" in cfg:
        from embedrl.evolution.evaluate import ENGINES, resolve_engine
        kind, cached = cfg.engine.get("kind"), cfg.engine.get("cached")
        if kind not in ENGINES:
            raise UserError(f"engine.kind = {kind!r}: expected one of {', '.join(ENGINES)}")
        if isinstance(cached, bool) or not isinstance(cached, int) or cached < 2:
            raise UserError(f"engine.cached = {cached!r}: expected an integer >= 2")
        from embedrl.evolution.laps import MODES
        laps, margin = cfg.engine.get("laps", "skip"), cfg.engine.get("lap_fire_margin", 0.01)
        if laps not in MODES:
            raise UserError(f"engine.laps = {laps!r}: expected one of {', '.join(MODES)}")
        max_range = float(cfg.sim.max_range) if "sim" in cfg else 1.5
        if isinstance(margin, bool) or not isinstance(margin, int | float) \
                or not 0 <= margin < max_range:
            raise UserError(f"engine.lap_fire_margin = {margin!r}: expected metres in "
                            f"[0, {max_range}) (sim.max_range)")
        if emb is not None or allocation:
            resolve_engine(kind, emb, cfg.get("device", "cpu"))  # fast where it cannot serve


def faults_of(cfg: DictConfig):
    """The ``faults`` group as a ``sim.faults.Faults`` (none where the config has none); a
    bad value is a UserError naming it."""
    from embedrl.sim.faults import Faults
    if "faults" not in cfg:
        return Faults()
    f = cfg.faults
    try:
        return Faults(str(f.get("kind", "none")), f.get("p", 0.0), f.get("k"),
                      f.get("sigma", 0.0))
    except ValueError as exc:
        raise UserError(str(exc)) from None


ONLINE_MODES = ("off", "align", "raw")


def online_mode(cfg: DictConfig) -> str:
    """``online.mode``: off (also when absent, and where YAML read a bare off as False),
    align or raw."""
    mode = cfg.online.get("mode", "off") if "online" in cfg else "off"
    return "off" if mode is False else mode


def _validate_online(cfg: DictConfig, emb) -> None:
    """``emb``: the embedding built from the config (None with policy=allocation)."""
    from embedrl.embedding.identity import Identity
    o = cfg.online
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
    n_d = cfg.collect.n_d if "collect" in cfg else None
    top = (n_d - 2) if isinstance(n_d, int) else None
    if isinstance(fresh, bool) or not isinstance(fresh, int) or fresh < 1 \
            or (top is not None and fresh > top):
        raise UserError(f"online.fresh = {fresh!r}: expected an integer from 1 to "
                        f"collect.n_d - 2 = {top} (readings replaced at each refit)")
    if emb is None or isinstance(emb, Identity):
        raise UserError(f"online={mode} refits an embedding: use it with isomap, kpca or a "
                        "plugin, not with identity or policy=allocation")
    if emb.projection != "line":
        raise UserError(f"online={mode} needs embedding.projection=line (the alignment "
                        "moves the training images that the line projection uses)")


def run_cli(main, argv: Sequence[str] | None = None) -> int:
    """Run ``main(argv)`` turning a ``UserError`` or ``ValueError`` into one line on stderr."""
    from embedrl.sim.arena import ArenaError
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        main(argv)
    except (UserError, ArenaError, ValueError) as exc:
        # ValueError: our own checks (Physics, Embedding params, plugins) name the bad value
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return 0
