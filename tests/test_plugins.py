"""Plugins from outside the package: found through EMBEDRL_PLUGIN_PATH, errors name the file."""

import subprocess
import sys
import textwrap

import pytest
import torch

from embedrl.embedding import PluginError, available, make_embedding

PLUGIN = '''
import numpy as np
from embedrl.embedding import Embedding


class FirstSensors(Embedding):
    """Keeps the first `dim` readings: trivial, but a real plugin."""

    def __init__(self, dim=2, offset=0, **kwargs):
        super().__init__(dim=dim, **kwargs)
        self.offset = offset

    def _embed(self, X):
        return X[:, self.offset:self.offset + self.dim]
'''


def make_plugin(root, name="firstsensors", module="first_sensors", body=PLUGIN,
                yaml=None):
    folder = root / name
    (folder / "embedding").mkdir(parents=True)
    (folder / f"{module}.py").write_text(textwrap.dedent(body))
    (folder / "embedding" / f"{name}.yaml").write_text(
        yaml or f"_target_: {module}.FirstSensors\ndim: ${{dim}}\noffset: 1\n")
    return folder


def test_plugin_found_through_env_var(tmp_path, monkeypatch):
    make_plugin(tmp_path)
    monkeypatch.setenv("EMBEDRL_PLUGIN_PATH", str(tmp_path))
    assert "firstsensors" in available()
    emb = make_embedding("firstsensors", dim=3)
    assert emb.offset == 1  # the YAML's parameter
    X = torch.rand(50, 12)
    emb.fit(X)
    assert emb.transform(X[:4]).shape == (4, 3)
    assert make_embedding("firstsensors", dim=2, offset=4).offset == 4


def test_plugin_folder_itself_on_the_path(tmp_path, monkeypatch):
    folder = make_plugin(tmp_path, name="direct", module="direct_mod")
    monkeypatch.setenv("EMBEDRL_PLUGIN_PATH", str(folder))
    assert "direct" in available()


def test_plugin_joins_hydra_config_group(tmp_path, monkeypatch):
    make_plugin(tmp_path)
    monkeypatch.setenv("EMBEDRL_PLUGIN_PATH", str(tmp_path))
    from embedrl.config import compose
    cfg = compose(["embedding=firstsensors", "sensors=24", "dim=3"])
    assert cfg.embedding._target_ == "first_sensors.FirstSensors" and cfg.embedding.dim == 3


def test_plugin_in_a_fresh_process_via_render(tmp_path):
    make_plugin(tmp_path)
    env = {**__import__("os").environ, "EMBEDRL_PLUGIN_PATH": str(tmp_path),
           "EMBEDRL_CACHE": str(tmp_path / "cache")}
    out = tmp_path / "e.png"
    r = subprocess.run([sys.executable, "-m", "embedrl.render", "embedding=firstsensors",
                        "sensors=12", "dim=2", "collect.pool=2000", "collect.n_d=300",
                        f"out={out}"], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 10_000


def test_class_that_is_not_an_embedding(tmp_path, monkeypatch):
    make_plugin(tmp_path, name="notemb", module="notemb_mod",
                body="class FirstSensors:\n    def __init__(self, dim=2):\n        pass\n")
    monkeypatch.setenv("EMBEDRL_PLUGIN_PATH", str(tmp_path))
    with pytest.raises(PluginError, match=r"notemb\.yaml.*not a subclass of "
                                          r"embedrl\.embedding\.Embedding"):
        make_embedding("notemb", dim=2)


def test_broken_yaml(tmp_path, monkeypatch):
    make_plugin(tmp_path, name="broken", module="broken_mod", yaml="_target_: [oops\n")
    monkeypatch.setenv("EMBEDRL_PLUGIN_PATH", str(tmp_path))
    with pytest.raises(PluginError, match=r"broken\.yaml: broken YAML"):
        make_embedding("broken", dim=2)


def test_missing_target_and_unimportable_module(tmp_path, monkeypatch):
    make_plugin(tmp_path, name="notarget", module="nt_mod", yaml="dim: 2\n")
    make_plugin(tmp_path, name="noimport", module="ni_mod", yaml="_target_: nowhere.Thing\n")
    monkeypatch.setenv("EMBEDRL_PLUGIN_PATH", str(tmp_path))
    with pytest.raises(PluginError, match=r"notarget\.yaml: needs a '_target_"):
        make_embedding("notarget", dim=2)
    with pytest.raises(PluginError, match=r"noimport\.yaml: cannot import _target_"):
        make_embedding("noimport", dim=2)


def test_entry_point_registration(monkeypatch):
    import embedrl.embedding.plugins as plugins

    class EP:
        name, value = "epfirst", "embedrl.embedding.identity:Identity"

    monkeypatch.setattr(plugins, "entry_points", lambda group: [EP()])
    assert "epfirst" in available()
    assert type(make_embedding("epfirst", dim=None)).__name__ == "Identity"
