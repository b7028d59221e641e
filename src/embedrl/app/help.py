"""``--help`` of the Hydra apps (``python -m embedrl``, ``python -m embedrl.rl``) without
composing a config: what Hydra would print, from the YAML and the config folders."""

from __future__ import annotations

import string

from omegaconf import OmegaConf

from embedrl.embedding.plugins import activate
from embedrl.paths import conf_dir


def config_groups() -> str:
    """Hydra's ``$APP_CONFIG_GROUPS``: each group of ``conf/`` and of the plugins' folders,
    with its options (``group: a, b, c``), as Hydra lists them."""
    groups: dict[str, set[str]] = {}
    for folder in [conf_dir(), *activate()]:
        for group in folder.iterdir():
            # Hydra's listing leaves out __pycache__ (Python writes one into a plugin's
            # folder once its module is imported), and hidden folders
            if group.is_dir() and group.name not in ("hydra", "__pycache__") \
                    and not group.name.startswith("."):
                groups.setdefault(group.name, set()).update(
                    p.stem for p in group.glob("*.yaml"))
    return "".join(f"{g}: {', '.join(sorted(groups[g]))}\n" for g in sorted(groups))


def print_help(config_name: str) -> None:
    """``--help``: ``hydra.help.template`` of ``conf/<config_name>.yaml``, written here rather
    than by Hydra, whose listing of the groups copies its whole config repository once per
    group (1.5 s of a 2 s ``--help``)."""
    help_node = OmegaConf.load(conf_dir() / f"{config_name}.yaml").hydra.help
    print(string.Template(help_node.template).safe_substitute(
        APP_CONFIG_GROUPS=config_groups()))
