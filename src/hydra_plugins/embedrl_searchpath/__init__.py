"""Hydra discovers this through the ``hydra_plugins`` namespace: it adds every embedrl
plugin folder to the config search path, so ``embedding=<plugin name>`` just works, in
``python -m embedrl`` and in Hydra's compose API alike."""

from hydra.core.config_search_path import ConfigSearchPath
from hydra.plugins.search_path_plugin import SearchPathPlugin


class EmbedrlPluginSearchPath(SearchPathPlugin):
    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        from embedrl.embedding.plugins import plugin_folders

        for folder in plugin_folders():
            search_path.append(provider="embedrl-plugin", path=f"file://{folder}")
