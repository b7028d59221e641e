"""Copy the jobs a grid worktree has moved on into this checkout's results/, to commit.

    python scripts/sync_grid.py ../grid [results/paper] [--commit SHA]

A long grid runs from a ``git worktree`` of a fixed commit (its edits cannot reach the
jobs); this copies back each job folder whose ``fitness.npy`` there records more
generations than here, and that no process holds (its ``.lock``), with the files a
committed round keeps.  A job that ran on a commit from before ``provenance.csv`` gets
one: the generations already here keep their rows (or, with none, ``--before``'s commit),
the new ones are the worktree's commit (``--commit``, default its HEAD).
"""

from __future__ import annotations

import argparse
import csv
import fcntl
import io
import shutil
import subprocess
from pathlib import Path

import numpy as np

KEPT = ("config.yaml", "metrics.csv", "best_genomes.csv", "fitness.npy")
COLUMNS = ["first_generation", "last_generation", "commit", "laps"]


def generations(folder: Path) -> int:
    path = folder / "fitness.npy"
    return np.load(path, mmap_mode="r").shape[0] if path.is_file() else 0


def busy(folder: Path) -> bool:
    lock = folder / ".lock"
    if not lock.is_file():
        return False
    with open(lock, "a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(handle, fcntl.LOCK_UN)
    return False


def rows_of(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def provenance(here: Path, there: Path, before: str, commit: str, old: int, new: int) -> str:
    """provenance.csv for a job moved from ``old`` to ``new`` generations."""
    rows = rows_of(there / "provenance.csv")        # written by a commit that keeps it
    if rows and int(rows[-1]["last_generation"]) >= new:
        pass
    else:
        rows = [r for r in rows_of(here / "provenance.csv")
                if int(r["first_generation"]) <= old]
        covered = int(rows[-1]["last_generation"]) if rows else 0
        if covered < old:
            rows.append({"first_generation": covered + 1, "last_generation": old,
                         "commit": before, "laps": "off"})
        rows.append({"first_generation": old + 1, "last_generation": new, "commit": commit,
                     "laps": "off"})
    out = io.StringIO()
    writer = csv.DictWriter(out, COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return out.getvalue()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("worktree", type=Path)
    ap.add_argument("results", nargs="?", default="results/paper")
    ap.add_argument("--commit", help="the commit the worktree's jobs ran on (default: HEAD)")
    ap.add_argument("--before", default="4a74f25",
                    help="the commit of generations already here with no provenance.csv")
    args = ap.parse_args()
    commit = args.commit or subprocess.run(
        ["git", "-C", str(args.worktree), "rev-parse", "--short=7", "HEAD"],
        capture_output=True, text=True, check=True).stdout.strip()
    src, dst = args.worktree / args.results, Path(args.results)
    moved = 0
    for fitness in sorted(src.glob("*/*/seed*/fitness.npy")):
        there = fitness.parent
        here = dst / there.relative_to(src)
        old, new = generations(here), generations(there)
        if new <= old or busy(there):
            continue
        here.mkdir(parents=True, exist_ok=True)
        for name in KEPT:
            shutil.copy2(there / name, here / name)
        (here / "provenance.csv").write_text(provenance(here, there, args.before, commit,
                                                        old, new))
        print(f"{here}: generations {old} -> {new}")
        moved += 1
    print(f"{moved} jobs copied")


if __name__ == "__main__":
    main()
