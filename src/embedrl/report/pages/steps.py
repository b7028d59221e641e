"""What a page's tables are made from, declared: each step one report command over
``results/`` (its runs, the conditions it reads, the contrasts it tests, where it writes),
run by ``python -m embedrl.report PAGE`` from the repository's root as a user would type it.

A step is data, not a command line: a page says ``Report(runs=("results/paper",),
evals=250, against="raw")`` or ``Study("embedrl.report.optimizers", ..., against=(
Against("input", "Isomap.72.2"), Against("es", "cma")))``, and ``argv`` spells it in the
command's own options, so that the page's spec reads as what the page is about, and a test
can parse every step with the command's real parser (``tests/test_pages.py``) before
anything runs.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from embedrl.config import UserError
from embedrl.report.select import Against


@dataclass(frozen=True)
class Report:
    """``python -m embedrl.report``: the runs under ``runs`` reported together into
    ``out``: summary, curves, Kaplan-Meier curves, and the contrasts: the paper's findings
    (``against`` None) or every other condition against ``against`` (a method, ``base``:
    each variant against the condition it varies, ``raw``: each reduction against the IBP
    over the same sonars), in the direction ``expect``. ``evals`` cuts every run at that
    budget; ``methods`` and ``arenas`` keep only those; ``embeddings`` draws each fit."""
    runs: tuple[str, ...]
    out: str
    evals: int | None = None
    methods: tuple[str, ...] = ()
    arenas: tuple[str, ...] = ()
    against: str | None = None
    expect: str = "above"
    embeddings: bool = True
    module = "embedrl.report"

    def arguments(self) -> list[str]:
        out = [*self.runs]
        if self.evals is not None:
            out += ["--evals", str(self.evals)]
        if self.methods:
            out += ["--methods", ",".join(self.methods)]
        if self.arenas:
            out += ["--arenas", ",".join(self.arenas)]
        if not self.embeddings:
            out.append("--no-embeddings")
        if self.against is not None:
            out += ["--against", self.against]
            if self.expect != "above":
                out += ["--expect", self.expect]
        return [*out, "--out", self.out]


def _against(contrasts: tuple[Against, ...]) -> list[str]:
    return [word for a in contrasts for word in ("--against", str(a))]


@dataclass(frozen=True)
class Study:
    """A report of its own (``module``: ``embedrl.report.embeddings``, ``.optimizers``,
    ``.compare``, ``.libraries``, ``.collections``) over ``runs``, the first its
    experiment's and the rest the baselines it is compared with, into ``out`` (None: the
    command's own default), the runs cut at ``evals`` where given, making the contrasts
    ``against`` (each condition against the one where a key has a value: the module's
    ``ACCEPTS`` says which keys; a page names every contrast it tests)."""
    module: str
    runs: tuple[str, ...]
    out: str | None = None
    evals: int | None = None
    against: tuple[Against, ...] = ()

    def arguments(self) -> list[str]:
        return [*self.runs, *(("--evals", str(self.evals)) if self.evals else ()),
                *(("--out", self.out) if self.out else ()), *_against(self.against)]


@dataclass(frozen=True)
class Holm:
    """``python -m embedrl.report.holm``: the page's one family, every p-value of
    ``sources`` (``FILE`` for its ``p_rank``, ``FILE:COLUMN`` otherwise) adjusted together
    into ``out`` (``holm.csv``), which the page's verdicts read."""
    sources: tuple[str, ...]
    out: str
    module = "embedrl.report.holm"

    def arguments(self) -> list[str]:
        return [*self.sources, "--out", self.out]


@dataclass(frozen=True)
class Evaluate:
    """``python -m embedrl.evaluate``: the best genomes of ``runs`` evaluated again
    (``overrides``: the worlds or faults, as Hydra overrides), rows beside the runs."""
    runs: str
    overrides: tuple[str, ...] = ()
    module = "embedrl.evaluate"

    def arguments(self) -> list[str]:
        return [self.runs, *self.overrides]


@dataclass(frozen=True)
class Transfer:
    """``python -m embedrl.report.transfer``: the rows ``Evaluate`` wrote for ``runs``,
    their tables and contrasts: each arena's own conditions, or all against the runs of
    the arena ``against``."""
    runs: str
    against: str | None = None
    module = "embedrl.report.transfer"

    def arguments(self) -> list[str]:
        return [self.runs, *(("--against", self.against) if self.against else ())]


@dataclass(frozen=True)
class Robustness:
    """``python -m embedrl.report.robustness``: the faults' rows ``rows`` into their
    tables and figures, ``out/<stem>_*``, with the contrasts ``against``."""
    rows: str
    out: str
    stem: str
    against: tuple[Against, ...] = ()
    module = "embedrl.report.robustness"

    def arguments(self) -> list[str]:
        return [self.rows, "--out", self.out, "--stem", self.stem, *_against(self.against)]


@dataclass(frozen=True)
class Copy:
    """A report written beside its runs (``source``), kept on the page as ``target``."""
    source: str
    target: str


Step = Report | Study | Holm | Evaluate | Transfer | Robustness | Copy


def argv(step: Step) -> list[str]:
    """``python``'s arguments for ``step`` (``-m MODULE ...``)."""
    return ["-m", step.module, *step.arguments()]


def run(step: Step, root: Path, page: str) -> None:
    """Run ``step`` from ``root``, echoing it as a command; a UserError naming it if it
    fails."""
    if isinstance(step, Copy):
        print("$ cp", step.source, step.target, flush=True)
        shutil.copyfile(root / step.source, root / step.target)
        return
    print("$ python", " ".join(argv(step)), flush=True)
    done = subprocess.run([sys.executable, *argv(step)], cwd=root)
    if done.returncode:
        raise UserError(f"page {page}: `python {' '.join(argv(step))}` failed "
                        f"(exit {done.returncode})")
