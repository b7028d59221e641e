"""The bottom of the package: the user's errors, the checks of one value, and composing
configs outside the Hydra app (render, report, tests) with Hydra's compose API.

Each config group is checked by the component that defines it (``evolution.validate``
gathers them); this module imports nothing of embedrl but ``paths`` and ``hydra_files``, so
every layer may use it."""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence

from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

import embedrl.hydra_files as hydra_files
from embedrl.paths import conf_dir


class UserError(ValueError):
    """A mistake in what the user asked for: printed as one line, exit status 2, no traceback.

    Raised where the bad value is found (a config key, a parameter, an arena file), naming
    it and what would be accepted. A ValueError, so that code calling embedrl from Python
    catches it as before; the commands catch only this class, so that any other exception (a
    bug here, in numpy, torch or numba) keeps its traceback."""


def check_integer(key: str, value, low: int = 1, high: int | None = None, what: str = "") -> int:
    """``value`` as an integer in [low, high], or a UserError naming ``key`` and it."""
    if isinstance(value, bool) or not isinstance(value, int) or value < low \
            or (high is not None and value > high):
        span = f"an integer >= {low}" if high is None else f"an integer from {low} to {high}"
        raise UserError(f"{key} = {value!r}: expected {span}{what}")
    return value


def integer_option(options: dict, key: str, default, low: int, high: int | None = None,
                   expected: str | None = None):
    """A command's ``key=value`` option as an integer in [low, high] (``default`` where it is
    absent), or a UserError naming the text given and ``expected``."""
    value = options.get(key)
    if value is None:
        return default
    try:
        return check_integer(key, int(value), low, high)
    except (ValueError, UserError):
        span = f"an integer >= {low}" if high is None else f"an integer from {low} to {high}"
        raise UserError(f"{key} = {value!r}: expected {expected or span}") from None


def check_number(key: str, value, low: float | None = None, open_low: bool = True,
                 high: float | None = None, what: str = "") -> float:
    """``value`` as a finite number (> low, or >= low with ``open_low`` False; < high), or a
    UserError naming ``key`` and it."""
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


def off_as_string(value):
    """A mode's value with YAML 1.1's reading of a bare ``off`` (False, as PyYAML and
    hand-written configs give it; "False" once interpolated) taken back to ``"off"``."""
    return "off" if value is False or value == "False" else value


def compose(overrides: Sequence[str] = (), keep_hydra: bool = False) -> DictConfig:
    """The app's config with ``overrides`` (``["arena=empty", "sensors=24"]``) applied.

    As inside the app, ``HydraConfig.get()`` then answers (the chosen options);
    ``keep_hydra`` keeps the ``hydra`` node (output folders) in the result."""
    # lazy: hydra, loaded only here
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.hydra_config import HydraConfig
    from hydra.errors import HydraException

    hydra_files.install()               # each config file read once a process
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


def run_cli(main, argv: Sequence[str] | None = None) -> int:
    """Run ``main(argv)`` turning a ``UserError`` into one line on stderr (exit status 2);
    any other exception keeps its traceback. The exit status is what ``main`` returns
    (None: 0)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        status = main(argv)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return status or 0


def embedding_name(cfg: DictConfig) -> str:
    """The option chosen in the ``embedding`` group (``isomap``, a plugin's name, ...)."""
    # lazy: hydra, loaded only here
    from hydra.core.hydra_config import HydraConfig
    if HydraConfig.initialized():
        return HydraConfig.get().runtime.choices.get("embedding", "embedding")
    return str(cfg.get("embedding_name", "embedding"))


def plain(node):
    """A config (or one of its groups) as plain dicts and lists, every interpolation
    resolved; a plain value as it is.  The one place below the app where OmegaConf's nodes
    turn into what the run spec (``evolution/spec.py``) and the layers below it take."""
    if OmegaConf.is_config(node):
        return OmegaConf.to_container(node, resolve=True)
    return node


def plain_config(cfg) -> dict:
    """A composed config (or a folder's) as a plain dict, ``hydra`` left out; a value that
    cannot be resolved is a UserError naming its key."""
    try:
        return {key: plain(cfg[key]) for key in cfg if key != "hydra"}
    except OmegaConfBaseException as exc:
        raise UserError(_first_line(exc)) from None


def config_yaml(config: dict) -> str:
    """A run folder's ``config.yaml`` text of a plain config (OmegaConf's layout, as
    every committed folder has it)."""
    return OmegaConf.to_yaml(OmegaConf.create(config))


def read_yaml_config(path) -> dict:
    """A YAML config file as OmegaConf reads it (``1e-3`` a float, as in Hydra's groups),
    interpolations kept as written; an ``OSError`` or a YAML error as they come."""
    return OmegaConf.to_container(OmegaConf.load(path), resolve=False)
