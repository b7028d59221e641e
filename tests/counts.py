"""docs/reliability.md's counts are the tally of a whole ``make test`` at the default budget,
written between two marker lines; a whole run whose tally differs fails, naming the lines
that differ (``EMBEDRL_WRITE_COUNTS=1 make test`` writes them instead)."""

from pathlib import Path

PAGE = Path(__file__).resolve().parents[1] / "docs" / "reliability.md"
BEGIN = "<!-- the counts of a whole `make test`, written and checked by tests/counts.py -->"
END = "<!-- end of the counts -->"
# tallies that depend on the machine's speed, printed by the run but not on the page
VARIES = ("kill soak: launches it took (each killed or ended)",)


def block(tally: dict) -> str:
    """The counts as the run prints them (alphabetical), between the markers."""
    lines = "".join(f"{count:>9,}  {key}\n" for key, count in sorted(tally.items())
                    if key not in VARIES)
    return f"{BEGIN}\n```\n{lines}```\n{END}"


def written(page: str) -> str:
    """The page's counts block, markers included; a ValueError where it has none."""
    if page.count(BEGIN) != 1 or page.count(END) != 1:
        raise ValueError(f"{PAGE.name} must hold the counts between {BEGIN!r} and {END!r}")
    start = page.index(BEGIN)
    return page[start:page.index(END) + len(END)]


def difference(page: str, tally: dict) -> list[str]:
    """The lines that the page's block and the tally's do not share (each marked with where
    it is: ``page:`` or ``run:``)."""
    have, want = written(page).splitlines(), block(tally).splitlines()
    return [f"page: {line}" for line in have if line not in want] + \
           [f"run:  {line}" for line in want if line not in have]


def check(tally: dict, write: bool) -> list[str]:
    """Compare (or, with ``write``, rewrite) the page's counts; the differences."""
    page = PAGE.read_text()
    differs = difference(page, tally)
    if differs and write:
        PAGE.write_text(page.replace(written(page), block(tally)))
        return []
    return differs
