"""``python -m embedrl.report.robustness ROWS.csv --out docs/robustness --stem grid``: the
tables and figure of sonar faults drawn again from the rows ``python -m embedrl.evaluate``
wrote (``robustness.csv``, or a committed copy), without evaluating anything.

Writes, for each fault kind in the rows (or ``--kind``), ``<stem>_<kind>.md`` and
``<stem>_<kind>_summary.csv`` (per arena, method and level: the runs' mean fitness with its
bootstrap 95 % interval, the median, the share kept and the level at which the mean halves),
``<stem>_<kind>.png``, and where methods have variants (``Isomap.72.2+noise0.05``),
``<stem>_<kind>_contrasts.csv`` / ``.md``: each against its base at every level (Welch's
interval, the rank test with Holm's adjustment over the file, the probability of
improvement).  ``--stem`` alone (no kind) where the rows hold one kind.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from embedrl.config import UserError, run_cli
from embedrl.evaluate.robustness import read_rows, write_reports


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(prog="python -m embedrl.report.robustness", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rows", type=Path, help="a robustness.csv")
    ap.add_argument("--out", type=Path, help="where to write (default: beside the rows)")
    ap.add_argument("--stem", default="robustness", help="the files' names begin with it")
    ap.add_argument("--kind", help="one fault kind of the rows (default: each)")
    args = ap.parse_args(argv)
    if not args.rows.is_file():
        raise UserError(f"{args.rows} is not a file: give a robustness.csv written by "
                        "python -m embedrl.evaluate")
    rows = read_rows(args.rows)
    kinds = sorted({r["kind"] for r in rows})
    if args.kind is not None and args.kind not in kinds:
        raise UserError(f"--kind {args.kind}: the rows hold {', '.join(kinds) or 'none'}")
    out = args.out or args.rows.parent
    out.mkdir(parents=True, exist_ok=True)
    chosen = [args.kind] if args.kind else kinds
    for kind in chosen:
        stem = args.stem if len(chosen) == 1 and args.kind is None and len(kinds) == 1 \
            else f"{args.stem}_{kind}"
        written = write_reports(rows, kind, out, stem)
        print("wrote " + ", ".join(str(p) for p in written))


if __name__ == "__main__":
    sys.exit(run_cli(main))
