"""Composing configs outside the Hydra app (render, report, tests) with Hydra's compose API."""

from __future__ import annotations

import hashlib
import sys
from collections.abc import Sequence

from omegaconf import DictConfig

from embedrl.paths import conf_dir


class UserError(Exception):
    """A mistake in what the user asked for: printed as one line, exit status 2, no traceback."""


def check_integer(key: str, value, low: int = 1, high: int | None = None, what: str = "") -> int:
    """``value`` as an integer in [low, high], or a UserError naming ``key`` and it."""
    if isinstance(value, bool) or not isinstance(value, int) or value < low \
            or (high is not None and value > high):
        span = f"an integer >= {low}" if high is None else f"an integer from {low} to {high}"
        raise UserError(f"{key} = {value!r}: expected {span}{what}")
    return value


def check_number(key: str, value, low: float | None = None, open_low: bool = True,
                 high: float | None = None, what: str = "") -> float:
    """``value`` as a finite number (> low, or >= low with ``open_low`` False; < high), or a
    UserError naming ``key`` and it."""
    import math
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if ok and low is not None:
        ok = value > low if open_low else value >= low
    if ok and high is not None:
        ok = value < high
    if not ok:
        span = "a finite number"
        if low is not None:
            span += f" {'>' if open_low else '>='} {low:g}"
        if high is not None:
            span += f" and < {high:g}"
        raise UserError(f"{key} = {value!r}: expected {span}{what}")
    return float(value)


def _register_resolvers() -> None:
    from omegaconf import OmegaConf

    from embedrl.app.names import method_name
    OmegaConf.register_new_resolver(
        "digest", lambda text: hashlib.sha1(str(text).encode()).hexdigest()[:8], replace=True)
    OmegaConf.register_new_resolver(
        "method", lambda e, s, d, policy="ibp", k=0, online="off", fault="none", p=0, fk=None,
        sigma=0, projection="line": method_name(str(e), int(s), int(d), str(policy), k,
                                                str(online), fault, p, fk, sigma,
                                                str(projection)),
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
        return check_integer(key, cfg.get(key), low=low)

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
        n = check_integer("policy.n_instances", cfg.policy.get("n_instances"))
        kind = cfg.policy.get("kind", "ibp")
        if kind not in ("ibp", "allocation"):
            raise UserError(f"policy.kind = {kind!r}: expected ibp or allocation "
                            "(choose with policy=ibp or policy=allocation)")
        if kind == "allocation":
            from embedrl.policy.allocation import Allocation
            Allocation(cfg.policy.get("k"), n)      # the one-line error for a bad k
            allocation = True
    if "es" in cfg:
        check_number("es.sigma0", cfg.es.get("sigma0"), low=0)
        popsize = cfg.es.get("popsize")
        if popsize is not None:
            check_integer("es.popsize", popsize, low=2, what=" (or null: pycma's default)")
        check_number("es.x0", cfg.es.get("x0"))
    if "collect" in cfg:
        c = cfg.collect
        for key in ("robots", "pool", "n_d"):
            check_integer(f"collect.{key}", c.get(key), low=2 if key == "n_d" else 1)
        if c.n_d > c.pool:
            raise UserError(f"collect.n_d = {c.n_d} is more than collect.pool = {c.pool}")
        check_number("collect.hold_min", c.get("hold_min"), low=0, what=" (seconds)")
        check_number("collect.hold_max", c.get("hold_max"), low=c.hold_min, open_low=False,
                     what=" (seconds, at least collect.hold_min)")
        check_integer("collect.seed", c.get("seed"), low=0)
        from embedrl.sim.arena import Arena, ArenaError
        try:
            Arena.load(str(c.get("arena")))
        except ArenaError as exc:
            raise UserError(f"collect.arena: {exc}") from None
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
        check_integer("engine.cached", cached, low=2)
        from embedrl.evolution.laps import MODES
        laps, margin = cfg.engine.get("laps", "skip"), cfg.engine.get("lap_fire_margin", 0.01)
        if laps not in MODES:
            raise UserError(f"engine.laps = {laps!r}: expected one of {', '.join(MODES)}")
        max_range = float(cfg.sim.max_range) if "sim" in cfg else 1.5
        check_number("engine.lap_fire_margin", margin, low=0, open_low=False, high=max_range,
                     what=" (metres inside the sonar range, sim.max_range)")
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
