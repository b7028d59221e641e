"""``python -m embedrl.evaluate FOLDER faults=dead faults.p=0,0.02,0.05,0.1,0.2``

Every finished run below FOLDER (a run folder, a sweep folder, or a committed round such as
``results/paper``) has its best genome evaluated again at each fault level, over ``draws``
fault draws (default 20) of the five starts, on the loop and engine it evolved on.  Writes
into FOLDER the rows of ``robustness.csv`` (method, arena, run, kind, level, fitness,
successes, draws: the mean over the draws of the fitness, summed over the starts, and of
the goals reached of 5; a later call replaces its own rows and keeps the others).  With
``faults=none`` (one draw) it gives back each run's recorded best fitness.

``python -m embedrl.evaluate FOLDER worlds=generated worlds.count=100 worlds.seed=0``
evaluates the best genomes instead in generated worlds that no training used, and writes
the rows of ``transfer_runs.csv`` (``evaluate/transfer.py``; ``worlds.obstacles``: the
worlds' blocks, default 2).

evaluate writes rows only; their tables and figures are the report's:
``python -m embedrl.report.robustness FOLDER/robustness.csv`` (fitness against level, a
line per method with a 95 % band over runs) and ``python -m embedrl.report.transfer
FOLDER [--against ARENA]``.

Options (key=value; a comma list sweeps the level): ``faults=none|dead|stuck|noise|
dropout``, ``faults.p`` (dead, stuck, dropout), ``faults.k`` (dead, stuck: exactly k
sonars), ``faults.sigma`` (noise), ``draws=20``, ``methods=IBP.6,Isomap.72.2``,
``arenas=one_obstacle``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from embedrl.config import UserError, run_cli
from embedrl.evaluate import parse_folder_options

_KEYS = {"faults", "faults.p", "faults.k", "faults.sigma", "draws", "methods", "arenas",
         "worlds", "worlds.count", "worlds.seed", "worlds.obstacles"}


def parse(argv: list[str]) -> tuple[Path, dict[str, str]]:
    return parse_folder_options(argv, _KEYS, "python -m embedrl.evaluate FOLDER faults=KIND "
                                "faults.p=0,0.05,0.1 [draws=20] [methods=...] [arenas=...]  or  "
                                "python -m embedrl.evaluate FOLDER worlds=generated "
                                "[worlds.count=100] [worlds.seed=0]")


def main(argv: list[str]) -> None:
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)
        return
    folder, options = parse(argv)
    if not folder.is_dir():
        raise UserError(f"{folder} is not a folder: give a run folder, a sweep folder or "
                        "results/paper")
    # the evaluations load torch: here, so that --help and a bad option's line come without it
    if any(k.startswith("worlds") for k in options):
        faults = sorted(k for k in options if k.startswith(("faults", "draws")))
        if faults:
            raise UserError(f"{', '.join(faults)}: not with worlds=... (one call each)")
        # lazy: the evaluations load torch; --help and a bad option's line come without it
        from embedrl.evaluate.transfer import evaluate_folder
    else:
        # lazy: as above
        from embedrl.evaluate.robustness import evaluate_folder
    written = evaluate_folder(folder, options)
    print("wrote " + ", ".join(str(p) for p in written))
    report = "transfer " + str(folder) if any(k.startswith("worlds") for k in options) \
        else "robustness " + str(folder / "robustness.csv")
    print(f"its tables and figure: python -m embedrl.report.{report}")


if __name__ == "__main__":
    sys.exit(run_cli(main))
