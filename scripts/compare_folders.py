"""Compare two trees of run folders file by file: ``python scripts/compare_folders.py A B``
(``--digest CACHE``: the digests of a cache's entries, for ``*.cache.sha256``).

The files of the byte promise (docs/reproducibility.md) must be equal byte for byte:
metrics.csv, fitness.npy, best_genomes.csv, online.csv and the cache digests
(``*.cache.sha256``: the readings and fitted embeddings).  checkpoint.pkl is compared by its
contents, value by value (arrays and floats bit for bit; its provenance generation by
generation), less what says when, where and by which commit it ran, not what it computed:
the provenance's commit (the checking machine may run a later one), the clocks (pycma's
timers, ``ElapsedWCTime``, and a fit's ``fit_seconds_``) and the folder it ran in (pycma's
logger's ``name_prefix``).  What says which machine and process made a folder
(machines.jsonl, embedrl.log, .hydra/, config.yaml's paths, the pictures) is not compared.
Exit 1 naming every file that differs.
"""

from __future__ import annotations

import hashlib
import math
import struct
import sys
from pathlib import Path

import numpy as np

EXACT = {"metrics.csv", "fitness.npy", "best_genomes.csv", "online.csv"}
# when, how long and where it ran, not what it computed: pycma's timers, a fit's seconds,
# and the folder pycma's (unused) logger would write to (an absolute path)
WALL_CLOCK = {"ElapsedWCTime", "fit_seconds_", "name_prefix"}


def _same_float(a: float, b: float) -> bool:
    return (a == b and math.copysign(1, a) == math.copysign(1, b)) or \
        (math.isnan(a) and math.isnan(b))


def _diff(a, b, path="", out=None, seen=None) -> list[str]:
    """Where two unpickled states differ in value (at most 10 places)."""
    out = [] if out is None else out
    seen = set() if seen is None else seen
    if len(out) > 10 or (id(a), id(b)) in seen or type(a).__name__ in WALL_CLOCK:
        return out
    seen.add((id(a), id(b)))
    if type(a) is not type(b):
        out.append(f"{path}: {type(a).__name__} against {type(b).__name__}")
    elif isinstance(a, np.ndarray) or (hasattr(a, "numpy") and hasattr(a, "dtype")):
        a, b = np.asarray(a), np.asarray(b)
        if a.dtype != b.dtype or a.shape != b.shape or a.tobytes() != b.tobytes():
            out.append(f"{path}: arrays differ")
    elif isinstance(a, dict):
        if set(a) != set(b):
            out.append(f"{path}: keys {sorted(map(str, set(a) ^ set(b)))}")
        for k in set(a) & set(b):
            if k not in WALL_CLOCK:
                _diff(a[k], b[k], f"{path}.{k}", out, seen)
    elif isinstance(a, list | tuple):
        if len(a) != len(b):
            out.append(f"{path}: lengths {len(a)} and {len(b)}")
        for i, (x, y) in enumerate(zip(a, b, strict=False)):
            _diff(x, y, f"{path}[{i}]", out, seen)
    elif isinstance(a, float):
        if not _same_float(a, b):
            out.append(f"{path}: {a!r} against {b!r}")
    elif isinstance(a, int | str | bytes | bool | type(None) | type):
        if a != b:
            out.append(f"{path}: {a!r} against {b!r}")
    elif callable(a) and hasattr(a, "__qualname__"):     # a function: the same one
        if (a.__module__, a.__qualname__) != (b.__module__, b.__qualname__):
            out.append(f"{path}: {a.__qualname__} against {b.__qualname__}")
    else:                                   # an object: what it pickles
        _diff(a.__reduce_ex__(4)[1:3], b.__reduce_ex__(4)[1:3], f"{path}<{type(a).__name__}>",
              out, seen)
    return out


def _feed(obj, digest, seen: dict) -> None:
    """Hash what ``obj`` holds, value by value, in the order ``_diff`` compares it (a
    pickle's bytes will not do: torch writes a fresh serialization id into each)."""
    def put(*parts):
        for part in parts:
            digest.update(part if isinstance(part, bytes) else str(part).encode())
            digest.update(b"\0")
    if type(obj).__name__ in WALL_CLOCK:
        return
    if id(obj) in seen:
        return put("ref", seen[id(obj)])
    seen[id(obj)] = len(seen)
    if isinstance(obj, np.ndarray) or (hasattr(obj, "numpy") and hasattr(obj, "dtype")):
        a = np.ascontiguousarray(np.asarray(obj))
        put("array", a.dtype.str, a.shape, a.tobytes())
    elif isinstance(obj, dict):
        put("dict", len(obj))
        for k in sorted(obj, key=str):
            if k not in WALL_CLOCK:
                put(repr(k))
                _feed(obj[k], digest, seen)
    elif isinstance(obj, list | tuple):
        put(type(obj).__name__, len(obj))
        for x in obj:
            _feed(x, digest, seen)
    elif isinstance(obj, float):
        put("float", struct.pack("<d", obj))
    elif isinstance(obj, int | str | bytes | bool | type(None)):
        put(type(obj).__name__, repr(obj))
    elif isinstance(obj, type) or (callable(obj) and hasattr(obj, "__qualname__")):
        put("named", obj.__module__, obj.__qualname__)
    else:
        put("object", type(obj).__module__, type(obj).__qualname__)
        _feed(obj.__reduce_ex__(4)[1:3], digest, seen)


def cache_digests(cache: Path) -> list[str]:
    """``kind/key digest`` of every entry of an EMBEDRL_CACHE (the readings, the fits): the
    digest of its contents (``_feed``), the same on any machine that computes the same."""
    from embedrl.cache import loads
    lines = []
    for path in sorted(cache.rglob("*.pkl")):
        digest = hashlib.sha256()
        _feed(loads(path.read_bytes()), digest, {})
        lines.append(f"{path.relative_to(cache)} {digest.hexdigest()}")
    return lines


def _checkpoint(path: Path):
    sys.path.insert(0, str(Path(__file__).parents[1] / "src"))
    from embedrl.cache import loads
    from embedrl.evolution.legacy import CheckpointUnpickler
    state = loads(path.read_bytes(), CheckpointUnpickler)
    # generation by generation, less the commit: a later commit continuing a folder starts
    # a row of its own
    state["provenance"] = [{k: v for k, v in row.items()
                            if k not in ("commit", "first_generation", "last_generation")}
                           for row in state.get("provenance", [])
                           for _ in range(int(row["first_generation"]),
                                          int(row["last_generation"]) + 1)]
    return state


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
            found = _diff(_checkpoint(left), _checkpoint(right))
            if found:
                differ.append(f"{left.relative_to(a)}: contents differ: {'; '.join(found)}")
        elif left.read_bytes() != right.read_bytes():
            differ.append(f"{left.relative_to(a)}: bytes differ")
    print(f"{seen} files compared, {len(differ)} differ")
    return differ


if __name__ == "__main__":
    if sys.argv[1:2] == ["--digest"] and len(sys.argv) == 3:
        print("\n".join(cache_digests(Path(sys.argv[2]))))
        sys.exit(0)
    if len(sys.argv) != 3:
        sys.exit("usage: python scripts/compare_folders.py A B | --digest CACHE")
    problems = compare(Path(sys.argv[1]), Path(sys.argv[2]))
    print("\n".join(problems))
    sys.exit(1 if problems else 0)
