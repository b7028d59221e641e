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

    search_path = _plugin_search_path()
    overrides = list(overrides) + ([f"hydra.searchpath=[{','.join(search_path)}]"]
                                   if search_path else [])
    try:
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            return hydra_compose(config_name="config", overrides=overrides)
    except (HydraException, OmegaConfBaseException) as exc:
        raise UserError(_first_line(exc)) from None


def _plugin_search_path() -> list[str]:
    try:
        from embedrl.embedding.plugins import config_search_path
    except ImportError:  # the embedding package is optional for the simulator alone
        return []
    return [f"file://{p}" for p in config_search_path()]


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
    """Run ``main(argv)`` turning a ``UserError`` or ``ValueError`` into one line on stderr."""
    from embedrl.sim.arena import ArenaError
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        main(argv)
    except (UserError, ArenaError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return 0
