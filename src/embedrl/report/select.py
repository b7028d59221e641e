"""Which runs a report reads: every job cut at one budget, and one job a condition.

A comparison at one budget (``--evals``) cuts each run at the first generation that reaches
it, so that jobs continued further (the paper grid's) stand beside the experiment's at equal
evaluations; where two folders hold one condition, the first folder's job is kept.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Hashable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from embedrl.config import UserError
from embedrl.runs import Job


def source_of(job: Job, folders: list[Path]) -> str:
    """The folder of ``folders``, as the command named it (``results/paper``: no machine's
    own path in a table), that holds ``job``; the job's own folder where none does."""
    parents = job.path.resolve().parents
    return str(next((f for f in folders if f.resolve() in parents), job.path))


def cut(job: Job, evals: int) -> Job:
    """``job`` with each run's rows up to the first generation reaching ``evals``; it is
    "finished" where every run got there."""
    metrics = {}
    for run, cols in job.metrics.items():
        reached = np.flatnonzero(cols["evaluations"] >= evals)
        end = int(reached[0]) + 1 if reached.size else len(cols["evaluations"])
        metrics[run] = {k: v[:end] for k, v in cols.items()}
    short = Job(job.path, job.arena, job.method, job.family, job.sensors, job.dim,
                min(job.max_evals, evals), job.config, metrics, job.status, job.note, job.label)
    reached_all = all(c["evaluations"][-1] >= evals for c in metrics.values())
    short.status = "finished" if reached_all and metrics else "running"
    return short


def only(jobs: list[Job], methods: str | None = None, arenas: str | None = None) -> list[Job]:
    """The jobs of the listed methods and arenas (comma lists; None: every one); a name that
    no job has is a UserError naming the ones there are."""
    for given, attr in ((methods, "method"), (arenas, "arena")):
        if given is None:
            continue
        wanted, have = set(given.split(",")), {getattr(j, attr) for j in jobs}
        if wanted - have:
            raise UserError(f"--{attr}s: no job of {', '.join(sorted(wanted - have))}; "
                            f"there are {', '.join(sorted(have))}")
        jobs = [j for j in jobs if getattr(j, attr) in wanted]
    return jobs


def first_of_each(jobs: Iterable[Job], key: Callable[[Job], Hashable | None],
                  evals: int | None = None) -> list[Job]:
    """The jobs with metrics whose ``key`` is not None, the first of each key (the first
    folder's), cut at ``evals`` where given."""
    out, seen = [], set()
    for j in jobs:
        k = key(j) if j.metrics else None
        if k is None or k in seen:
            continue
        seen.add(k)
        out.append(j if evals is None else cut(j, evals))
    return out


@dataclass(frozen=True)
class Against:
    """One contrast of a study: each condition against the one that differs from it only in
    ``key``, where ``key`` is ``value`` (``Against("es", "cma")``: each input under each
    optimizer against the same input under cma).  A page declares its studies' contrasts
    so (``pages/steps.py``); the command line spells one ``--against es=cma``."""
    key: str
    value: str

    def __str__(self) -> str:
        return f"{self.key}={self.value}"

    @property
    def short(self) -> str:
        """Its name in a table's columns: the reference's first word, lowercased
        (``p_rank_isomap`` for ``input=Isomap.72.2``, ``p_rank_cma`` for ``es=cma``)."""
        return self.value.split(".")[0].lower()


def against_option(ap: argparse.ArgumentParser, accepts: Mapping[str, tuple[str, ...] | None],
                   default: tuple[Against, ...]) -> None:
    """``--against KEY=VALUE``, repeated: the contrasts the study makes (``default`` where
    none is given; given any, only those).  ``accepts``: each key the study pairs on, and the
    values it takes (None: any); anything else is refused by the parser, naming them."""
    takes = "; ".join(f"{k}={'|'.join(v) if v else 'VALUE'}" for k, v in accepts.items())

    def parse(text: str) -> Against:
        key, sep, value = text.partition("=")
        if not sep or key not in accepts or not value or (
                accepts[key] is not None and value not in accepts[key]):
            raise argparse.ArgumentTypeError(f"{text!r}: expected KEY=VALUE, one of {takes}")
        return Against(key, value)

    ap.add_argument("--against", action="append", type=parse, metavar="KEY=VALUE",
                    help=f"a contrast: each condition against the one where KEY is VALUE "
                         f"({takes}); repeat for more; default: "
                         f"{' '.join(map(str, default))}")
    ap.set_defaults(against_default=default)


def contrasts_of(args: argparse.Namespace, several: tuple[str, ...] = ()) -> tuple[Against, ...]:
    """The contrasts ``--against`` asked for, or the study's default: one of each key,
    except the keys in ``several`` (a UserError names a key given twice)."""
    if not args.against:
        return args.against_default
    given = tuple(dict.fromkeys(args.against))
    for key in {a.key for a in given} - set(several):
        values = [a.value for a in given if a.key == key]
        if len(values) > 1:
            raise UserError(f"--against {key}= given {len(values)} times ({', '.join(values)}): "
                            f"this study makes one contrast of {key}")
    return given


def comparison_args(argv: list[str], name: str, doc: str, *,
                    accepts: Mapping[str, tuple[str, ...] | None] | None = None,
                    default: tuple[Against, ...] = ()) -> argparse.Namespace:
    """The command line of a comparison at one budget (``python -m embedrl.report.<name>
    results/<name> results/paper --out docs/<name> [--evals 250]``), checked."""
    ap = argparse.ArgumentParser(prog=f"python -m embedrl.report.{name}", description=doc,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", type=Path, nargs="+", metavar="folder",
                    help=f"multirun folders (results/{name} results/paper)")
    ap.add_argument("--out", type=Path, default=Path(f"docs/{name}"))
    ap.add_argument("--evals", type=int, default=250, help="the budget every job is cut at")
    if accepts:
        against_option(ap, accepts, default)
    args = ap.parse_args(argv)
    for folder in args.folders:
        if not folder.is_dir():
            raise UserError(f"{folder} is not a folder: give multirun folders such as "
                            f"results/{name} results/paper")
    if args.evals < 1:
        raise UserError(f"--evals {args.evals}: expected a budget >= 1")
    return args
