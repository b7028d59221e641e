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
import re
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import jinja2

from embedrl.config import UserError
from embedrl.report import tables
from embedrl.report.findings import ALPHA, TESTS
from embedrl.report.pages.steps import Step, run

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
class Figure:
    """A kind of picture the page shows: ``files``, a glob in the page's folder
    (``trajectories/*.png``) that its builds draw; ``shows``, what a reader sees in them.
    Every picture of the folder is one of its page's figures, and the page links each
    (tests/test_pages.py): a figure drawn but never shown, or shown but no longer drawn,
    fails there."""
    files: str
    shows: str

    def found(self, folder: Path) -> list[str]:
        """The files of ``folder`` (a page's) this figure names, sorted, from the folder."""
        return sorted(p.relative_to(folder).as_posix() for p in folder.glob(self.files))


# the pictures a folder's report draws (``python -m embedrl.report FOLDER``: report/folder.py)
CURVES = Figure("curves_*.png", "each arena's learning curves: best so far against "
                "evaluations, the mean of a condition's runs with its bootstrap band")
KM = Figure("km_*.png", "each arena's Kaplan-Meier curves: the share of runs not yet at "
            "5 of 5 against evaluations")
PROFILES = Figure("profiles_*.png", "each arena's performance profiles: the share of runs "
                  "at or above each fitness")
TRAJECTORIES = Figure("trajectories/*.png", "each condition's best policy driven from every "
                      "start pose")
EMBEDDINGS = Figure("embeddings/*.png", "each embedding's map of its training readings, "
                    "coloured by the direction and the distance of the nearest obstacle")


def under(folder: str, *figures: Figure) -> tuple[Figure, ...]:
    """``figures`` as a report into the page's subfolder ``folder`` draws them."""
    return tuple(Figure(f"{folder}/{f.files}", f.shows) for f in figures)


@dataclass(frozen=True)
class Page:
    """``name`` (``python -m embedrl.report NAME``); ``folder`` (from the repository's
    root) that its ``builds`` write from ``results/`` (``steps.py``: each report over
    which runs, which conditions, which contrasts); ``texts`` rendered with the fields
    that ``fields(folder)`` computes from the folder's CSVs (and ``figures``: each of
    ``figures``' globs to the files it finds); ``family``: the tests that share the page's
    one error rate; ``figures``: the pictures its builds draw."""
    name: str
    folder: str
    builds: tuple[Step, ...]
    texts: tuple[Text, ...]
    fields: Callable[[Path], dict]
    family: str = ""
    figures: tuple[Figure, ...] = ()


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


def evolved_by(runs: str, keep: Callable[[str], bool] = lambda job: True,
               root: Path = ROOT) -> dict[str, list[str]]:
    """The commits that computed the generations of the jobs under the results folder
    ``runs`` (each job's ``provenance.csv``), first seen first, each with its jobs
    (``arena/method/seedN``); ``keep`` chooses the jobs by that name."""
    found: dict[str, list[str]] = {}
    for path in sorted((root / runs).glob("**/provenance.csv")):
        job = path.parent.relative_to(root / runs).as_posix()
        if keep(job):
            for row in read_rows(path):
                jobs = found.setdefault(str(row["commit"]), [])
                if job not in jobs:
                    jobs.append(job)
    if not found:
        raise UserError(f"{runs}: no job with a provenance.csv (the page names who evolved it)")
    return found


def jobs_from(rows: list[dict], runs: str) -> int:
    """The rows of a summary.csv whose ``source`` is the results folder ``runs``
    (``results/paper``): the jobs that folder gave the page."""
    return sum(str(r["source"]).endswith(runs) for r in rows)


def one(rows, **keys) -> dict:
    """The one row of ``rows`` whose columns equal ``keys``; a UserError naming how many
    there were otherwise (the page's text and its data disagree)."""
    found = [r for r in rows if all(r[k] == v for k, v in keys.items())]
    if len(found) != 1:
        raise UserError(f"{len(found)} rows with {keys}: expected one")
    return found[0]


@dataclass(frozen=True)
class Tables:
    """A report folder's contrasts (``contrasts.csv`` or ``against.csv``) and
    ``summary.csv``, looked up as a page's text needs them."""
    contrasts: tuple[dict, ...]
    summary: tuple[dict, ...]

    @classmethod
    def read(cls, folder: Path, contrasts: str = "contrasts.csv") -> Tables:
        return cls(tuple(read_rows(folder / contrasts)), tuple(read_rows(folder / "summary.csv")))

    def c(self, arena: str, left: str) -> dict:
        """The one contrast of ``left`` in ``arena``."""
        return one(self.contrasts, arena=arena, left=left)

    def s(self, arena: str, method: str) -> dict:
        """The one summary row of ``method`` in ``arena``."""
        return one(self.summary, arena=arena, method=method)

    def in_arena(self, arena: str) -> list[dict]:
        """The contrasts of ``arena``, in the file's order."""
        return [r for r in self.contrasts if r["arena"] == arena]

    def arena(self, arena: str) -> list[dict]:
        """The summary rows of ``arena``."""
        return [r for r in self.summary if r["arena"] == arena]

    def arenas(self) -> list[str]:
        return list(dict.fromkeys(r["arena"] for r in self.contrasts))

    def tested(self) -> list[dict]:
        """The contrasts of two sets: each carries two or three tests of the page's family."""
        return [r for r in self.contrasts if r["right"] is not None]

    @property
    def tests(self) -> int:
        """The size of the file's Holm family: its rank, log-rank and non-inferiority tests."""
        return sum(r.get(column) is not None for r in self.tested() for column in TESTS)

    @property
    def margined(self) -> list[dict]:
        """The contrasts with a non-inferiority test (a margin)."""
        return [r for r in self.tested() if r.get("p_noninferior") is not None]

    def evaluations(self) -> str:
        """``1,001 to 1,008``: the evaluations a run, fewest to most."""
        low, high = (f(r["evaluations"] for r in self.summary) for f in (min, max))
        return f"{low:,}" if low == high else f"{low:,} to {high:,}"


# a verdict as a tally counts it ("3 hold, 1 in speed only")
TALLIED = {"holds": "hold", "holds in speed only": "in speed only",
           "holds within the margin": "within the margin", "not shown": "not shown",
           "reversed": "reversed", "reversed in speed": "reversed in speed"}


def tally(rows: list[dict]) -> str:
    """``6 in speed only, 1 not shown, 1 reversed``, in the order of ``TALLIED``."""
    counts = Counter(r["verdict"] for r in rows)
    return ", ".join(f"{counts[v]} {TALLIED[v]}" for v in TALLIED if counts[v])


def by_verdict(rows: list[dict]) -> dict[str, list[dict]]:
    """The rows of each verdict, verdicts in the order they first come."""
    out: dict[str, list[dict]] = {}
    for r in rows:
        out.setdefault(r["verdict"], []).append(r)
    return out


def with_page_p(rows: list[dict], holm: list[dict], name: str) -> list[dict]:
    """``rows`` of the page's table ``name``, each with ``p_page``: its p-value after Holm
    over the page's family (``holm.csv``'s ``p_holm_page``, matched by row; None where the
    row holds no test)."""
    page = {r["row"]: r["p_holm_page"] for r in holm if r["file"].endswith(f"/{name}")}
    return [{**row, "p_page": page.get(i)} for i, row in enumerate(rows, start=1)]


# --- the filters a template formats its fields with -----------------------------------

p = tables.pvalue          # a p-value as the tables write it (two significant digits)


def fixed(value, digits: int = 4) -> str:
    """A number to ``digits`` decimals as the tables write it (``-`` missing, ``inf``)."""
    return tables.num(value, f".{digits}f")


def thousands(value) -> str:
    return f"{value:,}"


def words(items, last: str = "and") -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    items = [str(i) for i in items]
    if len(items) < 2:
        return "".join(items)
    return f"{', '.join(items[:-1])} {last} {items[-1]}"


def span(pvalues) -> str:
    """``0.0012 to 0.48`` of a list of p-values, or ``1 in every row`` where they agree."""
    low, high = min(pvalues), max(pvalues)
    return f"{p(low)} in every row" if p(low) == p(high) else f"{p(low)} to {p(high)}"


def count_of(cell: str) -> int:
    """``19`` of a ``19/80`` cell."""
    return int(str(cell).split("/")[0])


def sentence(text) -> str:
    """``text`` with its first letter a capital (``the autoencoder`` opening a sentence)."""
    text = str(text)
    return text[:1].upper() + text[1:]


# a verdict said of several conditions at once ("A and B hold")
PLURAL = {"holds": "hold", "holds in speed only": "hold in speed only",
          "holds within the margin": "hold within the margin"}


def plural(verdict: str, count: int) -> str:
    return PLURAL.get(verdict, verdict) if count > 1 else verdict


ENVIRONMENT = jinja2.Environment(
    loader=jinja2.FileSystemLoader(TEMPLATES), undefined=jinja2.StrictUndefined,
    keep_trailing_newline=True, trim_blocks=True, lstrip_blocks=True, autoescape=False)
ENVIRONMENT.filters.update(p=p, fixed=fixed, thousands=thousands, words=words, plural=plural,
                           sentence=sentence, count_of=count_of)
ENVIRONMENT.globals.update(tally=tally, by_verdict=by_verdict, span=span, alpha=ALPHA,
                           evolved_by=evolved_by)
ENVIRONMENT.tests["startingwith"] = lambda value, prefix: str(value).startswith(prefix)


# --- rendering, checking, building ---------------------------------------------------------

def render(page: Page, root: Path = ROOT) -> dict[Path, str]:
    """Each target of ``page`` as it reads once rendered from the CSVs under ``root``."""
    folder = root / page.folder
    fields = {"figures": {f.files: f.found(folder) for f in page.figures},
              **page.fields(folder)}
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
    for step in page.builds:
        run(step, root, page.name)
    for path in write(page, root):
        print("rendered", path.relative_to(root).as_posix())
