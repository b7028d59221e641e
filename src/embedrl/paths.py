"""Where embedrl finds its configs and keeps its caches."""

from __future__ import annotations

import os
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from omegaconf import OmegaConf

from embedrl import portable

_PACKAGE = Path(__file__).resolve().parent


def conf_dir() -> Path:
    """The Hydra config folder: inside the package when installed from a wheel,
    else the repository's top-level ``conf/`` (editable installs, a checkout)."""
    for candidate in (_PACKAGE / "conf", _PACKAGE.parent.parent / "conf"):
        if (candidate / "config.yaml").is_file() or (candidate / "arena").is_dir():
            return candidate
    raise FileNotFoundError(f"embedrl's conf folder was not found next to {_PACKAGE}")


def repo_root() -> Path | None:
    """The checkout that holds ``src/embedrl``, or None for an installed wheel."""
    root = _PACKAGE.parent.parent
    return root if (root / "pyproject.toml").is_file() else None


def cache_dir() -> Path:
    """Shared on-disk cache (collected readings, fitted embeddings).

    ``EMBEDRL_CACHE`` overrides it; every job of a sweep must see the same folder."""
    env = os.environ.get("EMBEDRL_CACHE")
    if env:
        return Path(env)
    root = repo_root()
    return (root / ".cache") if root else Path.home() / ".cache" / "embedrl"


def _register_cache_resolver() -> None:
    """``${cache_dir:}`` in a config: the cache as an absolute path, resolved where the sweep
    starts. hydra/launcher=ray hands it to every Ray worker (a worker on another node does not
    inherit the driver's environment, and would otherwise fill a cache of its own)."""
    OmegaConf.register_new_resolver("cache_dir", lambda: str(cache_dir().resolve()),
                                    replace=True)
    OmegaConf.register_new_resolver("worker_env", worker_env, replace=True)
    OmegaConf.register_new_resolver("portable_mode", _portable_mode, replace=True)


def _portable_mode() -> bool:
    """``${portable_mode:}``: the mode this process started in (``embedrl.portable``), the
    config's default for ``portable``: a process is pinned, or not, before a config exists."""
    return portable.active()


def worker_env() -> dict:
    """``${worker_env:}``: what hydra/launcher=ray sets in every worker's environment: the
    cache as an absolute path, the driver's mode and, when portable, its pins (Ray starts a
    worker with the raylet's environment, not the driver's, and the worker loads numpy
    before a job could pin it)."""
    env = {"EMBEDRL_CACHE": str(cache_dir().resolve()),
           "EMBEDRL_PORTABLE": "1" if portable.active() else "0"}
    if portable.active():
        env.update(portable.PINS)
    return env


_register_cache_resolver()


def code_version() -> str:
    """The code that is running, for a run folder's ``provenance.csv``: the checkout's commit
    (``+`` where ``src/`` or ``conf/`` has uncommitted changes), or the installed version."""
    root = repo_root()
    if root is not None and (root / ".git").exists():
        try:
            def git(*args):
                return subprocess.run(["git", "-C", str(root), *args], capture_output=True,
                                      text=True, timeout=10, check=True).stdout.strip()
            commit = git("rev-parse", "--short=7", "HEAD")
            dirty = git("status", "--porcelain", "--", "src", "conf")
            return commit + ("+" if dirty else "")
        except (OSError, subprocess.SubprocessError):
            pass
    try:
        return f"embedrl {version('embedrl')}"
    except PackageNotFoundError:
        return "unknown"
