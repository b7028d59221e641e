"""A docs page as a spec: where its data comes from, and the text rendered from that data.

A page is a folder of ``docs/`` whose tables and figures the report commands write from
``results/`` (``builds``), and whose findings are templates (``texts``) rendered from those
tables: every number in a findings sentence is a field computed from the page's CSVs, so
that a changed CSV changes the sentence, or fails ``python -m embedrl.report --check``.

Why Jinja2 (the templates of mkdocs, already installed): the prose stays prose, readable and
editable as markdown, and each number is a named expression beside the words it belongs to.
``StrictUndefined`` makes a field the data lacks an error, not an empty string.
"""

from __future__ import annotations

import csv
import math
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import jinja2

from embedrl.config import UserError

TEMPLATES = Path(__file__).parent / "templates"
# the repository's root (src/embedrl/report/pages/..): pages are the repository's docs/,
# made from its results/, not part of an installed package's work
ROOT = Path(__file__).resolve().parents[4]


@dataclass(frozen=True)
class Text:
    """One rendered text: ``template`` (in ``pages/templates/``) into ``target`` (a path
    from the repository's root), the whole file, or only the block between ``begin`` and
    ``end`` (marker lines kept) where ``begin`` is given."""
    template: str
    target: str
    begin: str | None = None
    end: str | None = None


@dataclass(frozen=True)
class Page:
    """``name`` (``python -m embedrl.report NAME``); ``folder`` (from the repository's
    root) that its ``builds`` (argument lists of ``python -m ...``) write from
    ``results/``; ``texts`` rendered with the fields ``fields(folder)`` computes from the
    folder's CSVs; ``family``: the tests that share the page's one error rate."""
    name: str
    folder: str
    builds: tuple[tuple[str, ...], ...]
    texts: tuple[Text, ...]
    fields: Callable[[Path], dict]
    family: str = ""


# --- reading a page's data ---------------------------------------------------------------

def number(cell: str):
    """A CSV cell as the value it writes: int, float (``inf`` included), or the text;
    an empty cell is None."""
    if cell == "":
        return None
    for kind in (int, float):
        try:
            return kind(cell)
        except ValueError:
            pass
    return cell


def read_rows(path: Path) -> list[dict]:
    """The rows of a page's CSV, each value as ``number`` reads it."""
    if not path.is_file():
        raise UserError(f"{path}: no such file (build the page first: "
                        f"python -m embedrl.report PAGE)")
    with open(path, newline="") as f:
        return [{k: number(v) for k, v in row.items()} for row in csv.DictReader(f)]


# --- the filters a template formats its fields with -----------------------------------

def p(value) -> str:
    """A p-value as the tables write it (two significant digits)."""
    return "-" if value is None else f"{value:.2g}"


def fixed(value, digits: int = 4) -> str:
    if value is None:
        return "-"
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    return f"{value:.{digits}f}"


def thousands(value) -> str:
    return f"{value:,}"


def words(items, last: str = "and") -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    items = [str(i) for i in items]
    if len(items) < 2:
        return "".join(items)
    return f"{', '.join(items[:-1])} {last} {items[-1]}"


# a verdict said of several conditions at once ("A and B hold")
PLURAL = {"holds": "hold", "holds in speed only": "hold in speed only"}


def plural(verdict: str, count: int) -> str:
    return PLURAL.get(verdict, verdict) if count > 1 else verdict


ENVIRONMENT = jinja2.Environment(
    loader=jinja2.FileSystemLoader(TEMPLATES), undefined=jinja2.StrictUndefined,
    keep_trailing_newline=True, trim_blocks=True, lstrip_blocks=True, autoescape=False)
ENVIRONMENT.filters.update(p=p, fixed=fixed, thousands=thousands, words=words, plural=plural)


# --- rendering, checking, building ---------------------------------------------------------

def render(page: Page, root: Path = ROOT) -> dict[Path, str]:
    """Each target of ``page`` as it reads once rendered from the CSVs under ``root``."""
    fields = page.fields(root / page.folder)
    out: dict[Path, str] = {}
    for text in page.texts:
        # markdown's paragraphs: at most one blank line, whatever the template's loops leave
        body = re.sub(r"\n{3,}", "\n\n", ENVIRONMENT.get_template(text.template).render(**fields))
        target = root / text.target
        if text.begin is None:
            out[target] = body
            continue
        whole = out.get(target) or target.read_text()
        if whole.count(text.begin) != 1 or whole.count(text.end) != 1:
            raise UserError(f"{text.target} must hold {text.begin!r} and {text.end!r} once "
                            "each: the block the page renders")
        start = whole.index(text.begin) + len(text.begin)
        out[target] = whole[:start] + "\n" + body + whole[whole.index(text.end):]
    return out


def stale(page: Page, root: Path = ROOT) -> list[str]:
    """The targets of ``page`` whose committed text is not what its CSVs render."""
    return [path.relative_to(root).as_posix() for path, text in render(page, root).items()
            if not path.is_file() or path.read_text() != text]


def write(page: Page, root: Path = ROOT) -> list[Path]:
    """Render ``page``'s texts into their targets; the paths written."""
    rendered = render(page, root)
    for path, text in rendered.items():
        path.write_text(text)
    return list(rendered)


def build(page: Page, root: Path = ROOT) -> None:
    """Run the page's report commands (each from ``root``, as the page's README states
    them), then render its texts."""
    for argv in page.builds:
        print("$ python", " ".join(argv), flush=True)
        done = subprocess.run([sys.executable, *argv], cwd=root)
        if done.returncode:
            raise UserError(f"page {page.name}: `python {' '.join(argv)}` failed "
                            f"(exit {done.returncode})")
    for path in write(page, root):
        print("rendered", path.relative_to(root).as_posix())
