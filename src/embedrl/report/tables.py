"""How every report writes its tables: one rule for numbers and one for missing values.

A row is a dict; a value that is not there (no interval for a set of one, no run at 5 of
5, no reference to compare with) is ``None``.  In a CSV a missing value is an empty cell and
a float has four decimals unless its column says otherwise (``formats``); in markdown a
missing value is ``-``.  ``inf`` stays ``inf`` in both (an ERT where no run succeeded).
"""

from __future__ import annotations

import math

from embedrl.cache import csv_text

MISSING_MD = "-"


def missing(value) -> bool:
    return value is None or value == "" or (isinstance(value, float) and math.isnan(value))


def csv_cell(value, spec: str = ".4f") -> str:
    if missing(value):
        return ""
    if isinstance(value, float):
        return "inf" if math.isinf(value) else format(value, spec)
    return str(value)


def write_csv(rows: list[dict], columns: list[str], formats: dict[str, str] | None = None) -> str:
    """CSV text of ``rows`` in ``columns``: floats to four decimals (or ``formats[column]``),
    missing values empty."""
    formats = formats or {}
    return csv_text([{c: csv_cell(r.get(c), formats.get(c, ".4f")) for c in columns}
                     for r in rows], columns)


def num(value, spec: str = ".3f") -> str:
    """A number for a markdown cell (``-`` where missing, ``inf`` where infinite)."""
    if missing(value):
        return MISSING_MD
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    return format(value, spec)


def interval(mean, low, high, spec: str = ".3f") -> str:
    """``mean (low to high)``; the mean alone where the interval is missing or 0 wide."""
    if missing(mean):
        return MISSING_MD
    if missing(low) or missing(high) or low == high == mean:
        return num(mean, spec)
    return f"{num(mean, spec)} ({num(low, spec)} to {num(high, spec)})"


def pvalue(p) -> str:
    return MISSING_MD if missing(p) else f"{p:.2g}"


def markdown(head: list[str], rows: list[list]) -> str:
    """A markdown table: ``head`` and one list of cells per row (each cell a string, or a
    value written by ``num``)."""
    def cell(v):
        return v if isinstance(v, str) else num(v)
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"
