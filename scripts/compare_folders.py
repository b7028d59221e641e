"""Compare two trees of run folders file by file: ``python scripts/compare_folders.py A B``.

The files of the byte promise (docs/reproducibility.md) must be equal byte for byte:
metrics.csv, fitness.npy, best_genomes.csv, online.csv, the cache digests (``*.cache.sha256``:
the readings and fitted embeddings), and checkpoint.pkl's contents (its state, with the
commit of provenance left out, since the checking machine may run a later commit).  What
says which machine and process made a folder (machines.jsonl, embedrl.log, .hydra/,
config.yaml's paths, the pictures) is not compared.  Exit 1 naming every file that differs.
"""

from __future__ import annotations

import pickle
import sys
from pathlib import Path

EXACT = {"metrics.csv", "fitness.npy", "best_genomes.csv", "online.csv"}


def _checkpoint(path: Path) -> bytes:
    sys.path.insert(0, str(Path(__file__).parents[1] / "src"))
    from embedrl.evolution.legacy import CheckpointUnpickler
    with open(path, "rb") as f:
        state = CheckpointUnpickler(f).load()
    state["provenance"] = [{k: v for k, v in row.items() if k != "commit"}
                           for row in state.get("provenance", [])]
    return pickle.dumps(state, protocol=4)


def compare(a: Path, b: Path) -> list[str]:
    differ, seen = [], 0
    for left in sorted(a.rglob("*")):
        name = left.name
        if not left.is_file() or not (name in EXACT or name.endswith(".cache.sha256")
                                      or name == "checkpoint.pkl"):
            continue
        right = b / left.relative_to(a)
        seen += 1
        if not right.is_file():
            differ.append(f"{right}: missing")
        elif name == "checkpoint.pkl":
            if _checkpoint(left) != _checkpoint(right):
                differ.append(f"{left.relative_to(a)}: contents differ")
        elif left.read_bytes() != right.read_bytes():
            differ.append(f"{left.relative_to(a)}: bytes differ")
    print(f"{seen} files compared, {len(differ)} differ")
    return differ


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: python scripts/compare_folders.py A B")
    problems = compare(Path(sys.argv[1]), Path(sys.argv[2]))
    print("\n".join(problems))
    sys.exit(1 if problems else 0)
