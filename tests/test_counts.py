"""docs/reliability.md's counts: the block a whole run checks (tests/counts.py)."""

import re

import counts
import pytest


def page_tally(page: str) -> dict:
    tally = {}
    for line in counts.written(page).splitlines():
        if m := re.fullmatch(r"\s*([\d,]+)  (.+)", line):
            tally[m.group(2)] = int(m.group(1).replace(",", ""))
    return tally


def test_the_page_holds_one_block_as_the_run_prints_it():
    page = counts.PAGE.read_text()
    tally = page_tally(page)
    assert len(tally) > 10
    assert counts.written(page) == counts.block(tally)       # the run's own format
    assert counts.difference(page, tally) == []


def test_a_changed_count_is_named_and_a_machine_dependent_one_is_not():
    page = counts.PAGE.read_text()
    tally = page_tally(page)
    key = sorted(tally)[0]
    differs = counts.difference(page, {**tally, key: tally[key] + 1})
    assert len(differs) == 2 and all(key in d for d in differs)
    assert differs[0].startswith("page:") and differs[1].startswith("run:")
    assert counts.difference(page, {**tally, counts.VARIES[0]: 13}) == []
    missing = dict(tally)
    missing.pop(key)
    assert counts.difference(page, missing) == [d for d in differs if d.startswith("page:")]


def test_writing_replaces_the_block_and_nothing_else(tmp_path, monkeypatch):
    page = counts.PAGE.read_text()
    copy = tmp_path / "reliability.md"
    copy.write_text(page)
    monkeypatch.setattr(counts, "PAGE", copy)
    tally = {**page_tally(page), "a new check": 3}
    assert counts.check(tally, write=False) == ["run:          3  a new check"]
    assert counts.check(tally, write=True) == []
    text = copy.read_text()
    assert "        3  a new check" in text and counts.difference(text, tally) == []
    assert text.replace(counts.written(text), "") == page.replace(counts.written(page), "")


def test_a_page_without_its_markers_is_refused():
    with pytest.raises(ValueError, match="must hold the counts"):
        counts.written("# no counts here\n")
