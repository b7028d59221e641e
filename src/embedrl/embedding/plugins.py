"""Finding embeddings that live outside the package.

A plugin is a folder:

    <folder>/<module>.py             a class subclassing embedrl.embedding.Embedding
    <folder>/embedding/<name>.yaml   _target_: <module>.<Class>, and its parameters

Folders are searched under the repository's ``plugins/`` and under every path of the
environment variable ``EMBEDRL_PLUGIN_PATH`` (``os.pathsep``-separated; a path may be a
plugin folder itself or hold several).  Each folder goes on ``sys.path`` (its modules
import) and on Hydra's config search path (``hydra_plugins/embedrl_searchpath``).
An installed package registers instead through the entry-point group ``embedrl.plugins``
(``name = "package.module:Class"``).
"""

from __future__ import annotations

import os
import sys
from importlib.metadata import entry_points
from pathlib import Path

from embedrl.config import UserError
from embedrl.paths import conf_dir, repo_root

ENV_VAR = "EMBEDRL_PLUGIN_PATH"
ENTRY_POINT_GROUP = "embedrl.plugins"


class PluginError(UserError):
    """A plugin that cannot be used; the message names its file."""


def _is_plugin(folder: Path) -> bool:
    return (folder / "embedding").is_dir()


def plugin_folders() -> list[Path]:
    """Every plugin folder, in search order (repository first), each once."""
    roots: list[Path] = []
    root = repo_root()
    if root is not None:
        roots.append(root / "plugins")
    roots += [Path(p) for p in os.environ.get(ENV_VAR, "").split(os.pathsep) if p.strip()]
    found: list[Path] = []
    for r in roots:
        r = r.expanduser().resolve()
        if not r.is_dir():
            continue
        candidates = [r] if _is_plugin(r) else sorted(p for p in r.iterdir() if p.is_dir())
        for folder in candidates:
            if _is_plugin(folder) and folder not in found:
                found.append(folder)
    return found


def activate() -> list[Path]:
    """Put every plugin folder on ``sys.path``; returns them."""
    folders = plugin_folders()
    for folder in folders:
        if str(folder) not in sys.path:
            sys.path.append(str(folder))
    return folders


def config_files() -> dict[str, Path]:
    """name -> YAML of every embedding config: the package's first, then the plugins'.

    A plugin may not silently replace a built-in: the first one found wins."""
    files: dict[str, Path] = {}
    for folder in [conf_dir(), *activate()]:
        for path in sorted((folder / "embedding").glob("*.yaml")):
            files.setdefault(path.stem, path)
    return files


def entry_point_classes() -> dict[str, object]:
    """name -> entry point of installed packages registering under ``embedrl.plugins``."""
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}
