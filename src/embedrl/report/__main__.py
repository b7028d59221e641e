"""``python -m embedrl.report FOLDER``: figures and tables of a run or a whole multirun;
``python -m embedrl.report PAGE`` (``--all``): a docs page built from ``results/`` and its
findings rendered from its tables (``report/pages/``); ``--check``: every page's findings
rendered again from its committed CSVs, exit 1 naming each page that differs.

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


def main(argv: list[str]) -> int:
    """``python -m embedrl.report FOLDER ... [options]`` (``argv`` without the program):
    reads the run folders under each FOLDER, writes ``report/`` beside the first (or to
    ``--out``); a page's name builds the page; ``--help`` lists the options. A bad folder
    or option is a ``UserError``; the exit status (1: ``--check`` found a stale page)."""
    # lazy: the pages' registry is light; a page's spec loads jinja2 only when asked for
    from embedrl.report.pages import PAGES
    ap = argparse.ArgumentParser(prog="python -m embedrl.report", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", type=Path, nargs="*", metavar="folder",
                    help="a run folder or a multirun folder; several are reported together "
                         "(results/rl results/paper: PPO's curves beside CMA-ES's); or a "
                         f"page of docs/ to build from results/ ({', '.join(sorted(PAGES))}),"
                         " a name that is not a folder here")
    ap.add_argument("--all", action="store_true", help="build every page")
    ap.add_argument("--render", action="store_true",
                    help="with a page or --all: only render its findings from its "
                         "committed CSVs (no report run from results/)")
    ap.add_argument("--check", action="store_true",
                    help="render every page's findings from its committed CSVs; exit 1 "
                         "naming each page whose committed text differs")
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
    pages = [str(f) for f in args.folders if str(f) in PAGES and not f.is_dir()]
    if args.check or args.all or args.render or pages:
        return _pages(args, pages)
    if not args.folders:
        ap.error("give a folder, a page, --all or --check")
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
    return 0


def _pages(args, pages: list[str]) -> int:
    # lazy: the pages' specs load jinja2 and the page's own code, not needed for a folder
    from embedrl.report.pages import PAGES, load
    from embedrl.report.pages.page import ROOT, build, stale, write
    if len(pages) != len(args.folders):
        raise UserError("give pages or folders, not both: pages are "
                        f"{', '.join(sorted(PAGES))}")
    names = sorted(PAGES) if (args.all or args.check) and not pages else pages
    if not names:
        raise UserError("--render: give the pages to render, or --all")
    if not args.check:
        for name in names:
            if args.render:
                for path in write(load(name)):
                    print("rendered", path.relative_to(ROOT).as_posix())
            else:
                build(load(name))
        return 0
    differ = {name: stale(load(name)) for name in names}
    for name, paths in differ.items():
        if paths:
            print(f"page {name}: {', '.join(paths)} differ from what its CSVs render "
                  f"(python -m embedrl.report {name} writes them)")
        else:
            print(f"page {name}: as its CSVs render; one Holm family: {load(name).family}")
    return 1 if any(differ.values()) else 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
