"""What reads the folders and checkpoints of earlier versions, in one place, so that the
rest of the code reads as today's.

- ``upgrade_config``: a folder's config with the keys added since it was written, at the
  value its run had (and a YAML 1.1 bare ``off`` read as False taken as ``"off"``).
- ``upgrade_state``: a checkpoint's dict as a ``RunState`` (fields added since: their
  value for such a run).
- ``CheckpointUnpickler``: the class names that old pickles name, and where they live now.

Every committed folder under ``results/`` resumes and replays through these.
"""

from __future__ import annotations

import pickle
from pathlib import Path

import yaml

from embedrl.config import off_as_string
from embedrl.evolution.state import UNRECORDED, RunState

# ``conf/online/off.yaml`` and ``conf/faults/none.yaml``: what every run did before the
# online and faults groups existed
ONLINE_BEFORE = {"mode": "off", "every": 5, "fresh": 300}
FAULTS_BEFORE = {"kind": "none", "p": 0.0, "k": None, "sigma": 0.0}
# embeddings that gained ``method`` (exact, or an approximate fit) and ``landmarks``
APPROXIMATED = ("embedrl.embedding.isomap.Isomap", "embedrl.embedding.kpca.KernelPCA")


def upgrade_config(config: dict) -> dict:
    """Keys added since a folder's run was written, at the value that run had: folders
    written before ``policy.kind`` existed ran the IBP, before ``online`` existed they
    fitted the embedding once, before ``faults`` their sonars never failed, and before the
    optimizer was a group they ran pycma's CMA-ES, before ``collect.sensors``
    their collection robot had 72 sonars, before ``embedding.method`` Isomap and Kernel PCA
    were fitted exactly, before ``portable`` they ran unpinned.  (Engine keys it lacks take today's
    defaults: ``engine.Engine.from_config``.)"""
    policy = config.get("policy")
    if isinstance(policy, dict) and "kind" not in policy:
        config = {**config, "policy": {**policy, "kind": "ibp"}}
    if "policy" in config and "online" not in config:
        config = {**config, "online": dict(ONLINE_BEFORE)}
    online = config.get("online")
    if isinstance(online, dict) and "mode" in online:
        config = {**config, "online": {**online, "mode": off_as_string(online["mode"])}}
    if "policy" in config and "faults" not in config:
        config = {**config, "faults": dict(FAULTS_BEFORE)}
    es = config.get("es")
    if isinstance(es, dict) and "kind" not in es:   # before the optimizer was a group: pycma
        config = {**config, "es": {"kind": "cma", **es}}
    embedding = config.get("embedding")
    if isinstance(embedding, dict) and embedding.get("_target_") in APPROXIMATED \
            and "method" not in embedding:                  # before approximate fits
        config = {**config, "embedding": {**embedding, "method": "exact", "landmarks": 1000}}
    collect = config.get("collect")
    if isinstance(collect, dict) and "sensors" not in collect:   # a 72-sonar collection
        config = {**config, "collect": {**collect, "sensors": 72}}
    if "policy" in config and "portable" not in config:         # before portable mode
        config = {**config, "portable": False}
    return config


def read_config(path: Path) -> dict:
    """A run folder's ``config.yaml``, upgraded (``RunSpec.from_config`` reads it)."""
    return upgrade_config(yaml.safe_load(Path(path).read_text()))


def upgrade_provenance(rows: list[dict]) -> list[dict]:
    """provenance rows (of provenance.csv or a checkpoint) with the columns added since:
    generations made before portable mode were not computed portable."""
    return [{"portable": "false", **row} for row in rows]


def upgrade_state(saved: dict, read_provenance) -> RunState:
    """A checkpoint's payload as a ``RunState``: checkpoints written before fitness.npy
    existed have no fitness (None: it is not recorded for them), before provenance.csv
    their provenance is read from the folder (``read_provenance(generations)``), before
    online refits every run shares the fitted embedding, and before ``best_embeddings`` a
    refitted run's best genome scored under an embedding no longer known (``UNRECORDED``),
    and before portable mode no generation was computed portable."""
    saved = {k: v for k, v in saved.items() if k != "version"}
    saved.setdefault("fitness", None)
    if "provenance" not in saved:
        saved["provenance"] = read_provenance(saved["generation"])
    saved["provenance"] = upgrade_provenance(saved["provenance"])
    saved.setdefault("embeddings", None)
    if "best_embeddings" not in saved:   # which embedding each best genome scored under
        saved["best_embeddings"] = None if saved["embeddings"] is None \
            else [UNRECORDED] * len(saved["best_so_far"])
    saved.setdefault("online_rows", [])
    return RunState(**saved)


class CheckpointUnpickler(pickle.Unpickler):
    """Unpickles a checkpoint, finding the classes that moved since it was written."""

    MOVED = {
        # checkpoints written before optimizers were a group pickled pycma's generator as
        # embedrl.evolution.loop.SeededNormal
        ("embedrl.evolution.loop", "SeededNormal"):
            ("embedrl.evolution.optimizers.pycma_es", "SeededNormal"),
    }

    def find_class(self, module: str, name: str):
        if module.split(".")[0] == "cma":     # pycma's strategies, without scipy.stats
            # lazy: pycma is loaded only by a checkpoint that holds it
            from embedrl.evolution.optimizers.pycma_es import import_pycma
            import_pycma()
        return super().find_class(*self.MOVED.get((module, name), (module, name)))
