"""An on-disk cache shared by every job of a sweep.

Entries are keyed by a hash of everything that made them.  Each file carries a checksum
of its payload; a damaged file is rebuilt, with a warning.  Writes go to a temporary file
in the same folder and are renamed into place (atomic on POSIX), and an advisory lock
makes a second job wait for the first instead of building the same entry twice; two jobs
racing can never leave a half-written entry.

Every result file (metrics.csv, robot_steps.csv, a report's tables) is written through the
two helpers here too: ``atomic_write_bytes`` and ``csv_text``.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import os
import pickle
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from embedrl import portable
from embedrl.paths import cache_dir

_MAGIC = b"EMBEDRL-CACHE-1\n"


def key_of(parts: dict) -> str:
    """A short stable hash of a JSON-able dict; a portable process's entries (its readings
    and fits, the same bytes on any machine) are keyed apart from an unpinned one's."""
    if portable.active():
        parts = {**parts, "portable": portable.PIN_SET}
    blob = json.dumps(parts, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:20]


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the new, never a part."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def csv_text(rows: list[dict], columns: list[str], header: bool = True) -> str:
    """``rows`` as CSV text with ``columns`` in that order, "\n" line ends, header first."""
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=columns, lineterminator="\n")
    if header:
        writer.writeheader()
    writer.writerows(rows)
    return text.getvalue()


def dumps(obj: Any) -> bytes:
    payload = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    return _MAGIC + hashlib.sha256(payload).hexdigest().encode() + b"\n" + payload


def loads(data: bytes, unpickler: type[pickle.Unpickler] = pickle.Unpickler) -> Any:
    """Inverse of ``dumps``; ValueError when the bytes are damaged.  ``unpickler`` finds
    the classes (``evolution.legacy.CheckpointUnpickler``: those that moved)."""
    return unpickler(io.BytesIO(payload(data))).load()


def payload(data: bytes) -> bytes:
    """The pickle inside ``dumps``'s bytes, its checksum checked (nothing unpickled, no
    class loaded); ValueError when the bytes are damaged."""
    if not data.startswith(_MAGIC):
        raise ValueError("not an embedrl cache file")
    digest, _, pickled = data[len(_MAGIC):].partition(b"\n")
    if hashlib.sha256(pickled).hexdigest().encode() != digest:
        raise ValueError("checksum mismatch")
    return pickled


def digest(data: bytes) -> str:
    """The SHA-256 that ``dumps``'s bytes record of their pickle, checked against it (as
    ``payload``): one hash names a checkpoint and shows it whole."""
    payload(data)
    return data[len(_MAGIC):].partition(b"\n")[0].decode()


@contextlib.contextmanager
def _locked(path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        # lazy: fcntl is POSIX's
        import fcntl
    except ImportError:  # not POSIX: atomic rename alone still prevents corruption
        yield
        return
    with open(path.with_name(path.name + ".lock"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def cached(kind: str, parts: dict, build: Callable[[], Any], root: Path | None = None) -> Any:
    """The cached value for ``parts`` under ``<cache>/<kind>/``, built once if missing."""
    path = (root or cache_dir()) / kind / f"{key_of(parts)}.pkl"
    value = _try_load(path)
    if value is not None:
        return value
    with _locked(path):
        value = _try_load(path)  # another job may have built it while we waited
        if value is not None:
            return value
        value = build()
        atomic_write_bytes(path, dumps(value))
        meta = path.with_suffix(".json")
        atomic_write_bytes(meta, json.dumps(parts, indent=1, default=str).encode())
        return value


def _try_load(path: Path):
    if not path.is_file():
        return None
    try:
        return loads(path.read_bytes())
    except Exception as exc:
        warnings.warn(f"cache file {path} is damaged ({exc}); rebuilding it", stacklevel=3)
        return None
