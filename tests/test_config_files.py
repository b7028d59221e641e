"""embedrl.hydra_files: each config file read once a process, the composed configs Hydra's
own.  Every file the app's search path holds is loaded through the kept copy and through
Hydra's loader and compared; whole composes (a group option of each group, experiments,
conditions, plugins, launchers) are compared key for key with those Hydra makes alone."""

import copy
import os
import time

import pytest
from omegaconf import OmegaConf

from embedrl import hydra_files
from embedrl.config import compose
from embedrl.paths import conf_dir

# one option of every group at once, in turn (a file of each group at least once), then
# what composes whole configs of its own: the experiments, conditions, plugins, launchers
COMPOSES = [
    ["arena=empty", "embedding=kpca", "es=pgpe", "faults=noise", "logger=csv",
     "online=align", "policy=allocation", "engine=default"],
    ["arena=generated_k4", "embedding=umap", "es=ngopt", "faults=stuck", "logger=wandb",
     "online=raw", "sim.max_steps=300", "collect.n_d=400"],
    ["arena=two_obstacles", "embedding=autoencoder", "es=sep_cma", "faults=dead"],
    ["embedding=laplacian", "+experiment=paper"],
    ["+condition=isomap72_2_align", "hydra/launcher=ray"],
    ["+experiment=tune", "hydra/sweeper=optuna_resumable"],
]


def _sources():
    """The config sources of the app's search path (conf/, the plugins' folders, Hydra's own
    package), as Hydra builds them for a compose."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return list(GlobalHydra.instance().hydra.config_loader.repository.sources)


def _config_files(source):
    """Every config file a source holds, as the names Hydra loads them by."""
    root = hydra_files._file_of(source, "x.yaml")
    if root is None:
        return []
    root = root.parent
    return sorted(str(p.relative_to(root)) for p in root.rglob("*.yaml"))


def _loaded(source, name):
    result = source.load_config(name)
    return OmegaConf.to_container(result.config), result.header, result.path, result.provider


def test_every_file_of_the_search_path_loads_as_hydra_loads_it():
    hydra_files.install()
    sources = [s for s in _sources() if s.scheme() in ("file", "pkg")]
    assert {s.scheme() for s in sources} == {"file", "pkg"}
    count = 0
    for source in sources:
        for name in _config_files(source):
            kept = _loaded(source, name)
            again = _loaded(source, name)                    # from the kept copy
            with hydra_files.read_each_time():
                assert _loaded(source, name) == kept == again, (source.path, name)
            count += 1
    assert count > 60                 # conf/ alone holds some 70 files


def test_whole_composes_are_hydras_own_key_for_key():
    for overrides in COMPOSES:
        cached = compose(overrides, keep_hydra=True)
        with hydra_files.read_each_time():
            assert not hydra_files._ORIGINAL                 # Hydra's own loaders here
            reference = compose(overrides, keep_hydra=True)
        assert OmegaConf.to_container(cached) == OmegaConf.to_container(reference), overrides
    assert hydra_files._ORIGINAL                             # installed again after the block


def test_what_a_compose_changes_in_a_loaded_config_does_not_reach_the_next(tmp_path):
    from hydra._internal.core_plugins.file_config_source import FileConfigSource
    hydra_files.install()
    (tmp_path / "thing.yaml").write_text("# @package _global_\na: 1\nb: {c: [1, 2]}\n")
    source = FileConfigSource(provider="test", path=str(tmp_path))
    first = source.load_config("thing")
    first.config.b.c.append(3)
    first.config.a = 5
    first.header["package"] = "elsewhere"
    second = source.load_config("thing")
    assert OmegaConf.to_container(second.config) == {"a": 1, "b": {"c": [1, 2]}}
    assert second.header["package"] == "_global_"


def test_an_edited_file_is_read_again(tmp_path):
    from hydra._internal.core_plugins.file_config_source import FileConfigSource
    from hydra.plugins.config_source import ConfigLoadError
    hydra_files.install()
    path = tmp_path / "thing.yaml"
    path.write_text("a: 1\n")
    source = FileConfigSource(provider="test", path=str(tmp_path))
    assert source.load_config("thing").config.a == 1
    path.write_text("a: 2\n")                        # same size: the time tells it apart
    os.utime(path, ns=(time.time_ns(), path.stat().st_mtime_ns + 1_000_000))
    assert source.load_config("thing").config.a == 2
    path.write_text("a: 30\n")
    assert source.load_config("thing").config.a == 30
    path.unlink()
    with pytest.raises(ConfigLoadError, match="Config not found"):
        source.load_config("thing")


def test_a_copied_repository_shares_the_store_and_nothing_else():
    from hydra._internal.core_plugins.structured_config_source import StructuredConfigSource
    hydra_files.install()
    source = next(s for s in _sources() if isinstance(s, StructuredConfigSource))
    twin = copy.deepcopy(source)
    assert twin.store is source.store and type(twin) is StructuredConfigSource
    assert (twin.provider, twin.path) == (source.provider, source.path)
    with hydra_files.read_each_time():
        assert copy.deepcopy(source).store is not source.store       # Hydra's own copy
