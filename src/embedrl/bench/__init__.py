"""Benchmarks that print numbers: ``python -m embedrl.bench
{sim,embed,evolve,laps,optimizers,scale,startup,compose}``."""

from __future__ import annotations

import argparse

from embedrl.config import check_integer


def rounds_from(argv, *, prog: str, doc: str, default: int, what: str) -> int:
    """The ``--rounds N`` of a bench that takes nothing else (``startup``, ``compose``), its
    ``--help`` the module's docstring; a count below 1 is a one-line error."""
    ap = argparse.ArgumentParser(prog=prog, description=doc,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=default, help=what)
    return check_integer("--rounds", ap.parse_args(argv).rounds)
