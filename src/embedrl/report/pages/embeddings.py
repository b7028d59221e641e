"""docs/embeddings: every embedding on the paper's task, pooled by family against Isomap
(``families.csv``), the measures of each fit against its final fitness
(``correlation.csv``) and the autoencoder's own map against the translation
(``native.csv``); the page's tests one Holm family (``holm.csv``)."""

from __future__ import annotations

from functools import partial
from pathlib import Path

from embedrl.names import MethodId
from embedrl.report.findings import ALPHA
from embedrl.report.pages.page import (
    EMBEDDINGS,
    Figure,
    Page,
    Text,
    jobs_from,
    read_rows,
    with_page_p,
)
from embedrl.report.pages.steps import Holm, Study
from embedrl.report.select import Against

FOLDER = "docs/embeddings"
FAMILY = (f"{FOLDER}/families.csv", f"{FOLDER}/native.csv", f"{FOLDER}/correlation.csv:p")
# a family's name in a sentence
NAMES = {"Autoencoder": "the autoencoder", "Isomap": "Isomap", "KernelPCA": "Kernel PCA",
         "UMAP": "UMAP", "laplacian": "Laplacian Eigenmaps", "lle": "LLE", "pca": "PCA"}


def _seconds(times: list[float]) -> str:
    """``0.21 to 0.39 s``, two significant digits (one value where both round alike)."""
    low, high = f"{min(times):.2g}", f"{max(times):.2g}"
    return f"{low} s" if low == high else f"{low} to {high} s"


def native_job(job: str) -> bool:
    """A job folder (``arena/method/seedN``) of the autoencoder's own map (``+native``)."""
    return MethodId.parse(job.split("/")[1]).native


def fields(folder: Path) -> dict:
    holm = read_rows(folder / "holm.csv")
    families = with_page_p(read_rows(folder / "families.csv"), holm, "families.csv")
    summary = [r for r in read_rows(folder / "summary.csv") if r["projection"] == "line"]
    fits: dict[str, list[dict]] = {}
    for row in summary:
        fits.setdefault(row["family"], []).append(row)
    return {"families": families, "base": next(r for r in families if r["against"] is None),
            "against": [r for r in families if r["against"] is not None],
            "correlation": with_page_p(read_rows(folder / "correlation.csv"), holm,
                                   "correlation.csv"),
            "native": with_page_p(read_rows(folder / "native.csv"), holm, "native.csv"),
            "fits": fits, "holm": holm, "names": NAMES,
            "fit_time": {family: _seconds([r["fit_seconds"] for r in rows])
                         for family, rows in fits.items()},
            "shown": [r for r in holm if r["p_holm_page"] < ALPHA],
            "evaluations": sorted({r["evaluations"] for r in summary}),
            "jobs_of": partial(jobs_from, summary), "native_job": native_job,
            "line_job": lambda job: not native_job(job)}


PAGE = Page(
    name="embeddings",
    folder=FOLDER,
    builds=(Study("embedrl.report.embeddings", ("results/embeddings", "results/paper"),
                  out=FOLDER,
                  # each family pooled against Isomap's runs (families.csv), each native map
                  # against the translation of its condition (native.csv)
                  against=(Against("family", "Isomap"), Against("projection", "line"))),
            Holm(FAMILY, out=f"{FOLDER}/holm.csv")),
    texts=(Text("embeddings_readme.md.j2", f"{FOLDER}/README.md"),
           Text("embeddings_short.md.j2", "README.md",
                begin="<!-- which embedding: rendered by python -m embedrl.report embeddings -->",
                end="<!-- end of which embedding -->")),
    fields=fields,
    family="families.csv's rank tests, native.csv's and correlation.csv's, Holm-adjusted "
           "together (holm.csv)",
    figures=(Figure("curves_*.png", "each arena's learning curves, a panel an embedding, a "
                    "line a condition"),
             EMBEDDINGS,
             Figure("fitness_vs_trustworthiness.png", "a point a condition: its final "
                    "fitness against its fit's trustworthiness"),
             Figure("native_vs_line.png", "the autoencoder's own map against the "
                    "translation, a point a condition")),
)
