"""The run spec: built once from the composed config, what a folder's config.yaml reads back
into, and the one place below the app where a config is read."""

import ast
from pathlib import Path

import pytest

import embedrl
from embedrl.config import UserError, compose
from embedrl.evolution.checkpoint import RunFolder
from embedrl.evolution.legacy import read_config
from embedrl.evolution.spec import RunSpec
from embedrl.sim.faults import Faults
from embedrl.sim.physics import Physics

PACKAGE = Path(embedrl.__file__).resolve().parent
BELOW_THE_APP = ("sim", "embedding", "policy", "evolution", "evaluate")


@pytest.mark.parametrize("overrides", [
    ["embedding=isomap", "sensors=24", "dim=2"],
    ["embedding=identity", "sensors=6", "es=pgpe", "faults=noise"],
    ["embedding=kpca", "sensors=24", "dim=5", "online=align", "arena=two_obstacles"],
    ["policy=allocation", "policy.k=3", "arena=generated", "arena.per_generation=2"],
], ids=lambda o: " ".join(o))
def test_a_folder_reads_back_into_the_same_spec(tmp_path, overrides):
    spec = RunSpec.from_config(compose(overrides))
    RunFolder(tmp_path).prepare(spec.config)
    again = RunSpec.from_config(read_config(tmp_path / "config.yaml"), process=False)
    assert again == spec
    RunFolder(tmp_path / "b").prepare(again.config)      # and writes the same file again
    assert (tmp_path / "config.yaml").read_text() == (tmp_path / "b" / "config.yaml").read_text()


def test_its_parts_are_the_components_values():
    spec = RunSpec.from_config(compose(["embedding=isomap", "sensors=12", "faults=dead",
                                        "faults.p=0.1", "sim.max_steps=500", "runs=3"]))
    assert spec.faults == Faults("dead", p=0.1) and spec.sim == Physics(max_steps=500)
    assert (spec.sensors, spec.runs, spec.embedding_name) == (12, 3, "isomap")
    assert spec.embedding["_target_"] == "embedrl.embedding.isomap.Isomap"
    assert spec.policy.kind == "ibp" and spec.online.mode == "off"
    allocation = RunSpec.from_config(compose(["policy=allocation", "policy.k=4"]))
    assert allocation.embedding is None and allocation.policy.k == 4


@pytest.mark.parametrize("overrides, message", [
    (["sensors=7"], "sensors = 7: expected a divisor of 72"),
    (["faults=dead", "faults.p=2"], "faults.p = 2"),
    (["embedding=isomap", "collect.n_d=5"], "collect.n_d = 5: Isomap with n_neighbors = 10"),
])
def test_a_bad_value_is_refused_where_the_spec_is_built(overrides, message):
    with pytest.raises(UserError, match=message.replace("(", r"\(")):
        RunSpec.from_config(compose(overrides))


def test_below_the_app_nothing_imports_omegaconf():
    found = []
    for package in BELOW_THE_APP:
        for path in sorted((PACKAGE / package).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text())):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                    [node.module or ""] if isinstance(node, ast.ImportFrom) else []
                found += [f"{path.relative_to(PACKAGE)}: {n}" for n in names
                          if n.split(".")[0] == "omegaconf"]
    assert found == []
