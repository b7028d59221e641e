"""The docs pages as specs (report/pages/): each page's findings are rendered from its
committed CSVs, so a stale page fails here, a changed CSV changes the page, and a findings
sentence holds no number that its CSVs do not (config values aside)."""

import argparse
import importlib
import re
import shutil
from functools import partial
from pathlib import Path

import jinja2
import pytest

from embedrl.config import UserError
from embedrl.report.__main__ import main
from embedrl.report.pages import PAGES, load
from embedrl.report.pages.page import ROOT, TEMPLATES, render, stale
from embedrl.report.pages.steps import Copy, Evaluate, Robustness, Study, Transfer, argv

# numbers a findings sentence may type: the grid's sensor counts, dims, runs, rounds and
# the 5 of 5 goals, and so the method labels built of them (Isomap.72.10); SPEC's findings
# are named 1 to 3; the intervals are 95 %; seeds 0 and 1; an episode's time-out, 10,000 steps;
# the sonars and readings a bench sweeps (120, 360 sonars; 3,000 and 30,000 readings)
CONFIG = {"0", "1", "95", "10000", "72", "24", "12", "6", "4", "3", "10", "5", "2", "20", "28",
          "100", "250", "500", "1000", "120", "360", "3000", "30000"}


def test_every_committed_page_is_what_its_csvs_render():
    assert main(["--check"]) == 0


def _shifted(text: str) -> str:
    """A CSV with every number of its data rows moved by 1 (a p-value, a mean, a count)."""
    lines = text.splitlines(keepends=True)
    def shift(match):
        number = match.group(0)
        return str(int(number) + 1) if number.lstrip("-").isdigit() else f"{float(number) + 1:.4f}"
    return lines[0] + "".join(re.sub(r"(?<![\w.])-?\d+(\.\d+)?(?![\w.])", shift, line)
                              for line in lines[1:])


def _copy_or_touch(source, target):
    if str(source).endswith(".png"):
        Path(target).touch()
    else:
        shutil.copy2(source, target)


@pytest.mark.parametrize("name", sorted(PAGES))
def test_a_changed_csv_makes_the_page_stale(name, tmp_path):
    page = load(name)
    # the docs' tables and texts (a page may read another's: tune reads the paper's round),
    # and the pictures as empty files: a page lists the figures it finds
    shutil.copytree(ROOT / "docs", tmp_path / "docs", copy_function=_copy_or_touch,
                    ignore=shutil.ignore_patterns("*.gif", "__pycache__"))
    shutil.copy(ROOT / "README.md", tmp_path / "README.md")
    assert stale(page, tmp_path) == []
    noticed = {}
    for path in sorted((tmp_path / page.folder).rglob("*.csv")):
        text = path.read_text()
        path.write_text(_shifted(text))
        try:
            noticed[path.relative_to(tmp_path).as_posix()] = bool(stale(page, tmp_path))
        except (KeyError, ValueError, TypeError, UserError, jinja2.TemplateError):  # broken
            noticed[path.relative_to(tmp_path).as_posix()] = True
        path.write_text(text)
    # the files of a page's tests: each must reach its text
    tested = {n for n in noticed if n.endswith("contrasts.csv")
              or n.rsplit("/", 1)[-1] in ("against.csv", "holm.csv")}
    assert tested and all(noticed[n] for n in tested), noticed
    assert stale(page, tmp_path) == []


def test_a_shifted_csv_moves_every_number_of_its_rows():
    assert _shifted("a,b,c\nIBP.72,0.5,3\n") == "a,b,c\nIBP.72,1.5000,4\n"


def _literal_numbers(template: str) -> list[str]:
    """The numbers typed in a template's findings (between ``{# findings #}`` and
    ``{# end of the findings #}``), every field, tag and comment taken out."""
    regions = re.findall(r"\{# findings #\}(.*?)\{# end of the findings #\}", template, re.S)
    text = re.sub(r"\{\{.*?\}\}|\{%.*?%\}|\{#.*?#\}", " ", " ".join(regions), flags=re.S)
    return re.findall(r"\d[\d,.]*\d|\d", text)


@pytest.mark.parametrize("path", sorted(TEMPLATES.glob("*.j2")), ids=lambda p: p.name)
def test_a_findings_sentence_types_no_number_but_config_values(path):
    assert "{# findings #}" in path.read_text(), f"{path.name} marks no findings"
    # a run of 7 or more digits is a commit (evolved by 3445063): a count has its commas
    typed = [n for n in _literal_numbers(path.read_text()) if not re.fullmatch(r"\d{7,}", n)
             and not all(part.replace(",", "") in CONFIG for part in n.split("."))]
    assert typed == [], f"{path.name} types {typed}: make them fields of the page's CSVs"


def test_the_check_of_numbers_can_fail():
    template = ("3 runs\n{# findings #}IBP.72 holds: {{ x | p }}, 0.4984 of 12"
                "{# end of the findings #}")
    assert _literal_numbers(template) == ["72", "0.4984", "12"]


def test_the_readme_holds_the_rendered_paragraph():
    rendered = render(load("paper"))
    readme = rendered[ROOT / "README.md"]
    assert readme == (ROOT / "README.md").read_text()
    block = readme.split("<!-- the paper's findings")[1].split("<!-- end of")[0]
    assert "tests of a round one Holm family" in block


def test_a_page_that_is_not_there_is_one_line():
    with pytest.raises(UserError, match="no page 'nope'"):
        load("nope")
    assert Path(ROOT / "docs" / "paper" / "findings.md").is_file()


HOLM_PAGES = ("docs/generalization", "docs/embeddings", "docs/optimizers", "docs/rl")


@pytest.mark.parametrize("folder", HOLM_PAGES)
def test_a_pages_family_is_every_raw_p_of_its_files_holm_adjusted_by_hand(folder):
    """holm.csv against its sources read here with the csv module: each raw p is the
    file's own cell, and p_holm_page is Holm by hand over all of them (the i-th smallest
    times m - i, kept monotone, at most 1)."""
    import csv
    with open(ROOT / folder / "holm.csv", newline="") as f:
        family = list(csv.DictReader(f))
    sources: dict = {}
    for test in family:
        if test["file"] not in sources:
            with open(ROOT / test["file"], newline="") as f:
                sources[test["file"]] = list(csv.DictReader(f))
        assert float(sources[test["file"]][int(test["row"]) - 1][test["column"]]) == \
            pytest.approx(float(test["p"]), rel=1e-9), test
    ps = [float(t["p"]) for t in family]
    m, running = len(ps), 0.0
    for rank, i in enumerate(sorted(range(m), key=lambda i: ps[i])):
        running = max(running, min(1.0, (m - rank) * ps[i]))
        assert float(family[i]["p_holm_page"]) == pytest.approx(running, rel=1e-3, abs=1e-12)


@pytest.mark.parametrize("path", ["docs/paper/contrasts.csv", *(
    f"docs/paper/rounds/{n}/contrasts.csv" for n in (100, 250, 500)),
                                  "docs/future/allocation/against.csv",
                                  "docs/future/online/against.csv", "docs/scale/against.csv",
                                  "docs/tune/evaluation/against.csv"])
def test_every_verdict_reads_its_two_tests_in_the_direction_the_file_gives(path):
    """Each committed verdict against its row's own numbers: held where its adjusted rank p
    is below 0.05 in the direction of P(left > right), within the margin where only its
    non-inferiority test rejects, in speed where only the log-rank rejects, in the
    direction of its observed minus expected."""
    import csv
    with open(ROOT / path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["right"]]
    assert rows
    for r in rows:
        want = -1 if r["expect"] == "below" else 1
        rank, logrank = float(r["p_holm"]), float(r["p_logrank_holm"] or 1)
        if rank < 0.05:
            way = 1 if float(r["prob_improvement"]) > 0.5 else -1
            assert r["verdict"] == ("holds" if way == want else "reversed"), r
        elif r.get("p_noninferior_holm") and float(r["p_noninferior_holm"]) < 0.05:
            assert r["verdict"] == "holds within the margin", r
        elif logrank < 0.05:
            way = 1 if float(r["logrank_excess"]) > 0 else -1
            assert r["verdict"] == ("holds in speed only" if way == want
                                    else "reversed in speed"), r
        else:
            assert r["verdict"] == "not shown", r


class _Parsed(Exception):
    """Raised by the commands' parser once it has read a step: the step's options are the
    command's, and nothing of its work runs."""


@pytest.mark.parametrize("name", sorted(PAGES))
def test_each_step_of_a_page_is_read_by_its_commands_own_parser(name, monkeypatch):
    real = argparse.ArgumentParser.parse_args

    def parse_then_stop(self, args=None, namespace=None):
        raise _Parsed(real(self, args, namespace))      # a bad option exits 2 before this
    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", parse_then_stop)
    written = set()                # the folders whose reports a Copy may take (Transfer's)
    for step in load(name).builds:
        if isinstance(step, Copy):
            assert Path(step.source).parent.as_posix() in written, step
            continue
        inputs = ([step.rows] if isinstance(step, Robustness) else [step.runs]
                  if isinstance(step, Evaluate | Transfer) else list(getattr(step, "runs", ())))
        assert all((ROOT / i).exists() for i in inputs), (step, "reads what is not committed")
        if isinstance(step, Transfer):
            written.add(step.runs)
        if isinstance(step, Evaluate):             # Hydra-style overrides, its own reader
            from embedrl.evaluate.__main__ import parse
            folder, options = parse(step.arguments())
            assert folder == Path(step.runs) and len(options) == len(step.overrides)
            continue
        module = importlib.import_module(step.module if step.module != "embedrl.report"
                                         else "embedrl.report.__main__")
        with pytest.raises(_Parsed):
            module.main(step.arguments())
        assert argv(step)[:2] == ["-m", step.module]


@pytest.mark.parametrize("name", sorted(PAGES))
def test_each_study_of_a_page_names_the_contrasts_it_tests(name):
    """A study that makes contrasts (its module's ``ACCEPTS``) is told them by the page's
    spec, every one: none is left to the command's default, so the spec is the one place
    that says what a page tests, and a contrast the module would make that the page does
    not name is not made (``--against`` given, only those)."""
    for step in load(name).builds:
        accepts = getattr(importlib.import_module(getattr(step, "module", "embedrl")),
                          "ACCEPTS", None)
        if accepts is None or not isinstance(step, Study | Robustness):
            continue
        assert step.against, (step.module, "names no contrast: its module's default is used")
        assert {a.key for a in step.against} <= set(accepts), step.against
        assert argv(step).count("--against") == len(step.against)


def test_a_study_makes_the_contrasts_it_is_told_and_refuses_others_in_one_line(capsys):
    from embedrl.report.select import Against, comparison_args, contrasts_of
    accepts = {"input": ("IBP.72", "Isomap.72.2"), "es": None}
    default = (Against("input", "Isomap.72.2"),)
    parse = partial(comparison_args, name="x", doc="", accepts=accepts, default=default)
    assert contrasts_of(parse([str(ROOT)])) == default
    told = contrasts_of(parse([str(ROOT), "--against", "es=pgpe", "--against", "input=IBP.72"]))
    assert told == (Against("es", "pgpe"), Against("input", "IBP.72"))
    for bad in ("input=IBP.6", "family=Isomap", "es=", "es"):
        with pytest.raises(SystemExit) as exited:
            parse([str(ROOT), "--against", bad])
        assert exited.value.code == 2
        error = capsys.readouterr().err.strip().splitlines()[-1]
        assert error.endswith(f"'{bad}': expected KEY=VALUE, one of input=IBP.72|Isomap.72.2; "
                              "es=VALUE"), error
    twice = parse([str(ROOT), "--against", "es=pgpe", "--against", "es=cem"])
    with pytest.raises(UserError, match=r"--against es= given 2 times \(pgpe, cem\)"):
        contrasts_of(twice)


def test_a_report_step_spells_its_options():
    from embedrl.report.pages.steps import Report
    step = Report(runs=("results/a", "results/b"), evals=250, methods=("IBP.6", "Isomap.72.2"),
                  arenas=("empty",), against="raw", expect="below", embeddings=False, out="x")
    assert argv(step) == ["-m", "embedrl.report", "results/a", "results/b", "--evals", "250",
                          "--methods", "IBP.6,Isomap.72.2", "--arenas", "empty",
                          "--no-embeddings", "--against", "raw", "--expect", "below",
                          "--out", "x"]


@pytest.mark.parametrize("name", sorted(PAGES))
def test_every_figure_and_file_a_page_links_is_there(name):
    """The pictures and files each rendered text links (``![...](x.png)``, ``[...](x.csv)``)
    exist beside it: a report that stopped drawing a figure, or a renamed table, fails here
    instead of leaving a broken link on the page."""
    for target, text in render(load(name)).items():
        for link in re.findall(r"\]\(([^)\s#]+)(?:#[^)]*)?\)", text):
            if "://" in link:
                continue
            assert (target.parent / link).exists(), f"{target.relative_to(ROOT)} links {link}"


@pytest.mark.parametrize("name", sorted(PAGES))
def test_every_picture_of_a_page_is_a_declared_figure_and_the_page_shows_it(name):
    """A page's spec names the figures its builds draw (``Page.figures``): every picture in
    its folder is one of them, each of them finds a picture, and some markdown file of the
    folder links each picture (one drawn but never shown on the page fails here)."""
    page = load(name)
    folder = ROOT / page.folder
    pictures = {p.relative_to(folder).as_posix() for p in folder.rglob("*.png")}
    declared: set[str] = set()
    for figure in page.figures:
        found = figure.found(folder)
        assert found, f"{name}: the figure {figure.files!r} finds no picture in {page.folder}"
        declared.update(found)
    assert sorted(pictures - declared) == [], f"{name}: pictures no figure of the spec names"
    shown = {(md.parent / link).resolve()
             for md in folder.rglob("*.md")
             for link in re.findall(r"\]\(([^)\s#]+\.png)\)", md.read_text())}
    unshown = sorted(p for p in pictures if (folder / p).resolve() not in shown)
    assert unshown == [], f"{name}: pictures no page of {page.folder} links"


def test_a_figure_finds_its_pictures_by_glob(tmp_path):
    from embedrl.report.pages.page import Figure, under
    (tmp_path / "trajectories").mkdir()
    for name in ("curves_empty.png", "curves_two.png", "gap.png", "trajectories/a.png"):
        (tmp_path / name).write_bytes(b"")
    assert Figure("curves_*.png", "").found(tmp_path) == ["curves_empty.png", "curves_two.png"]
    assert Figure("trajectories/*.png", "").found(tmp_path) == ["trajectories/a.png"]
    assert [f.files for f in under("rounds/*", Figure("km_*.png", "x"))] == ["rounds/*/km_*.png"]


def test_evolved_by_reads_each_jobs_provenance(tmp_path):
    from embedrl.report.pages.page import evolved_by
    header = "first_generation,last_generation,commit,laps\n"
    for job, rows in (("a/IBP.6/seed0", ["1,4,aaaaaaa,off", "5,9,bbbbbbb,skip"]),
                      ("b/IBP.6/seed0", ["1,9,bbbbbbb,skip"]),
                      ("b/Isomap.72.2+native/seed0", ["1,9,ccccccc,skip"])):
        (tmp_path / "runs" / job).mkdir(parents=True)
        (tmp_path / "runs" / job / "provenance.csv").write_text(header + "\n".join(rows) + "\n")
    assert evolved_by("runs", root=tmp_path) == {
        "aaaaaaa": ["a/IBP.6/seed0"], "bbbbbbb": ["a/IBP.6/seed0", "b/IBP.6/seed0"],
        "ccccccc": ["b/Isomap.72.2+native/seed0"]}
    assert list(evolved_by("runs", lambda job: "native" not in job, root=tmp_path)) == [
        "aaaaaaa", "bbbbbbb"]
    with pytest.raises(UserError, match="no job with a provenance.csv"):
        evolved_by("nothing", root=tmp_path)
