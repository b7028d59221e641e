"""The docs pages as specs (``page.py``), one module a page; ``python -m embedrl.report
PAGE`` builds one, ``--all`` every one, ``--check`` re-renders every page's texts from its
committed CSVs and names those that differ."""

from __future__ import annotations

import importlib

from embedrl.config import UserError

# name -> the module whose PAGE it is (a plain registry: a new page is one line and a file)
PAGES = {
    "embeddings": "embedrl.report.pages.embeddings",
    "future": "embedrl.report.pages.future",
    "generalization": "embedrl.report.pages.generalization",
    "optimizers": "embedrl.report.pages.optimizers",
    "paper": "embedrl.report.pages.paper",
    "rl": "embedrl.report.pages.rl",
    "robustness": "embedrl.report.pages.robustness",
    "scale": "embedrl.report.pages.scale",
    "tune": "embedrl.report.pages.tune",
}


def load(name: str):
    """The ``Page`` called ``name``; a UserError naming the pages there are."""
    if name not in PAGES:
        raise UserError(f"no page {name!r}: the pages are {', '.join(sorted(PAGES))}")
    return importlib.import_module(PAGES[name]).PAGE
