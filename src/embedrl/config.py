"""Composing configs outside the Hydra app (render, report, tests) with Hydra's compose API."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from omegaconf import DictConfig

from embedrl.paths import conf_dir


class UserError(Exception):
    """A mistake in what the user asked for: printed as one line, exit status 2, no traceback."""


def compose(overrides: Sequence[str] = ()) -> DictConfig:
    """The app's config with ``overrides`` (``["arena=empty", "sensors=24"]``) applied."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from hydra.core.hydra_config import HydraConfig
    from omegaconf import open_dict

    try:
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = hydra_compose(config_name="config", overrides=list(overrides),
                                return_hydra_config=True)
    except (HydraException, OmegaConfBaseException) as exc:
        raise UserError(_first_line(exc)) from None
    # as inside the app: HydraConfig.get() answers (the chosen options), cfg has no 'hydra'
    HydraConfig.instance().set_config(cfg)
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


def validate(cfg: DictConfig) -> None:
    """Check the top-level keys before any work starts; a UserError names the bad value."""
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
    if isinstance(dim, bool) or not isinstance(dim, int) or not 1 <= dim <= sensors:
        raise UserError(f"dim = {dim!r}: expected an integer from 1 to sensors = {sensors}")
    for key in ("runs", "max_evals"):
        if key in cfg:
            integer(key)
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
