"""Holm's correction over a page's comparisons: every raw p-value of the CSVs a page quotes,
adjusted together as one family (each report adjusts only its own file's).

    python -m embedrl.report.holm docs/generalization/transfer_contrasts.csv \\
        docs/generalization/collections_means.csv:p_kruskal --out docs/generalization/holm.csv

Each argument is ``FILE``, ``FILE:COLUMN`` or ``FILE:COLUMN:KEYS``: the column of raw
p-values (default ``p_rank``, the rank tests of the contrasts), and the columns that name one
test (comma-separated; default: each row is a test) where a file repeats a test's p-value
on several rows (``collections_means.csv:p_kruskal:arena,collection``, one test a
collection); an empty cell is no test.  Writes ``--out``:
a row per test (file, its row, the row's text cells as its label, the column, the raw
p-value, the file's own Holm p-value where it has a ``p_holm`` column, and the page's).
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

from embedrl.config import UserError, run_cli
from embedrl.report import stats, tables

COLUMNS = ["file", "row", "label", "column", "p", "p_holm_file", "p_holm_page"]


def _number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def tests_of(path: Path, column: str, keys: list[str] | None = None) -> list[dict]:
    """The tests of one CSV: a row each with a value in ``column`` (one per value of
    ``keys`` where given)."""
    if not path.is_file():
        raise UserError(f"{path}: no such file (give FILE or FILE:COLUMN of a CSV)")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for name in [column, *(keys or [])]:
        if rows and name not in rows[0]:
            raise UserError(f"{path}: no column {name!r}; its columns are "
                            f"{', '.join(rows[0])}")
    out, seen = [], set()
    for i, r in enumerate(rows, start=1):
        if r[column] in ("", None):
            continue
        if keys:
            key = tuple(r[k] for k in keys)
            if key in seen:
                continue
            seen.add(key)
            label = " | ".join(f"{k} {r[k]}" for k in keys)
        else:
            label = " | ".join(v for k, v in r.items() if v and not _number(v) and k != column)
        out.append({"file": path.as_posix(), "row": i, "label": label, "column": column,
                    "p": float(r[column]),
                    "p_holm_file": float(r["p_holm"]) if r.get("p_holm") else None})
    return out


def page_rows(arguments: list[str]) -> list[dict]:
    """Every test the arguments name, with Holm's adjustment over all of them."""
    rows = []
    for arg in arguments:
        name, _, rest = arg.partition(":")
        column, _, keys = rest.partition(":")
        rows += tests_of(Path(name), column or "p_rank", keys.split(",") if keys else None)
    if not rows:
        raise UserError("no p-value in " + ", ".join(arguments))
    stats.holm_columns(rows, {"p": "p_holm_page"})
    return rows


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m embedrl.report.holm",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="+", help="FILE or FILE:COLUMN of raw p-values")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    rows = page_rows(args.files)
    args.out.write_text(tables.write_csv(rows, COLUMNS, {c: ".4g" for c in COLUMNS[4:]}))
    print(f"wrote {args.out}: {len(rows)} tests, "
          f"{sum(r['p_holm_page'] < 0.05 for r in rows)} below 0.05 after Holm over all")


if __name__ == "__main__":
    sys.exit(run_cli(main))
