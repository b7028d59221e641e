"""``python -m embedrl.report FOLDER``: figures and tables of a run or a whole multirun.

Writes into ``FOLDER/report/`` (or ``--out``): ``curves_<arena>.png`` (the paper's
Figures 9 to 11), ``summary.csv`` and ``summary.md``, ``embeddings/`` (Figure 7 for each
embedding, sensor count and dim), ``trajectories/`` (each condition's best policy),
``contrasts.csv`` (the paper's findings tested as contrasts between sets of its conditions,
with a verdict each, where the folder holds them: ``findings.py``), ``km_<arena>.png`` and
``profiles_<arena>.png`` (Kaplan-Meier curves of the evaluations to the first 5 of 5 and
performance profiles of the final fitness, for the sets the findings compare:
``distributions.py``) and ``report.md`` with all of them.  ``--evals N`` reports every run
cut at the first generation that reaches N evaluations (an earlier round of a grid
continued since): tables, curves and the distributions, no best policies or embeddings
(those are of the runs' ends).  A sweep still
running, or with failed jobs, is reported on what has finished, and the report says what
is missing.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from embedrl.config import UserError, run_cli


def main(argv: list[str]) -> None:
    """``python -m embedrl.report FOLDER ... [options]`` (``argv`` without the program):
    reads the run folders under each FOLDER, writes ``report/`` beside the first (or to
    ``--out``); ``--help`` lists the options. A bad folder or option is a ``UserError``."""
    ap = argparse.ArgumentParser(prog="python -m embedrl.report", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", type=Path, nargs="+", metavar="folder",
                    help="a run folder or a multirun folder; several are reported together "
                         "(results/rl results/paper: PPO's curves beside CMA-ES's)")
    ap.add_argument("--out", type=Path, help="where to write (default FIRST_FOLDER/report)")
    ap.add_argument("--no-embeddings", action="store_true",
                    help="draw no embedding pictures (they refit from the cache); those "
                         "in the folder are kept")
    ap.add_argument("--evals", type=int, metavar="N",
                    help="cut every run at the first generation reaching N evaluations")
    ap.add_argument("--against", metavar="LABEL",
                    help="test every other condition of LABEL's arena against it (a method "
                         "or a label of summary.csv), with 'base' each variant "
                         "(Isomap.72.2+align) against its base (Isomap.72.2), with 'raw' "
                         "each reduction against IBP over the same sonars (and lead.csv: "
                         "the lead against the sonars): against.csv, with the contrasts' "
                         "tests")
    ap.add_argument("--expect", choices=("above", "below"), default="above",
                    help="the direction --against's verdicts test: the others above it "
                         "(default) or below it")
    ap.add_argument("--methods", metavar="M1,M2",
                    help="report only these methods (a comma list: IBP.6,Isomap.72.2+align)")
    ap.add_argument("--arenas", metavar="A1,A2", help="report only these arenas (a comma list)")
    args = ap.parse_args(argv)
    if args.evals is not None and args.evals < 1:
        raise UserError(f"--evals {args.evals}: expected a budget >= 1")
    for folder in args.folders:
        if not folder.is_dir():
            raise UserError(f"{folder} is not a folder: give a run folder (outputs/...) or a "
                            "multirun folder (multirun/...)")
    # lazy: the report's modules load matplotlib, scipy and torch; --help and a bad option's
    # line come without them
    from embedrl.report.folder import write_report
    write_report(args)


if __name__ == "__main__":
    sys.exit(run_cli(main))
