# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Your own embedding
#
# An embedding is a class with one method to write: `_embed`, from training readings
# `[n, D]` to images `[n, dim]`. The base class does the rest: scaling the images to
# [0, 1], the paper's translation of new readings, devices and caching. This notebook
# writes one (a Gaussian random projection, from scikit-learn), checks it the way every
# built-in embedding is checked, evolves policies over it and over Isomap, and reads the
# comparison with the statistics the reports use.
#
# A random projection keeps distances between readings roughly, but knows nothing of the
# manifold they lie on: whether that matters for the robot is the question.

# %% tags=["parameters"]
ARENA = "one_obstacle"    # where the two embeddings are compared
SENSORS = 72              # sonars (a divisor of 72)
N_D = 1000                # training readings (the paper: 3,000)
RUNS = 4                  # runs of each embedding (the paper: 20)
MAX_EVALS = 24            # fitness evaluations a run (the paper: about 1,000)
WORK = None               # a folder to keep the plugin and the runs in (None: a temporary one)

# %%
import embedrl  # noqa: F401  (first: it pins the libraries' code paths before they load)

import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
from IPython.display import Image
from sklearn.random_projection import GaussianRandomProjection

from embedrl.config import compose
from embedrl.embedding import Embedding, EmbeddingCheckError, available, check_embedding
from embedrl.embedding.collect import collect_readings
from embedrl.evolution.loop import evolve
from embedrl.report import stats
from embedrl.report.embedding_plot import embedding_figure
from embedrl.sim import Physics

work = Path(WORK) if WORK else Path(tempfile.mkdtemp(prefix="embedrl-own-embedding-"))
plugin = work / "plugins" / "random_projection"
(plugin / "embedding").mkdir(parents=True, exist_ok=True)
# the shell cells run `python` (this notebook's own) with the parameters above
os.environ["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"
os.environ.update(WORK=str(work), SENSORS=str(SENSORS))
print("plugin and runs go to", work)

# %% [markdown]
# ## A first try, and what the check says of it
#
# The class takes its parameters in `__init__` (stored as they are: no work there, as in
# scikit-learn), and `_embed` fits. `check_embedding` runs, in turn, every check a built-in
# embedding passes, and stops at the first that fails with one line.

# %%
class ForgetfulProjection(Embedding):
    """A random projection that draws a new matrix at every fit."""

    def _embed(self, X: np.ndarray) -> np.ndarray:
        return GaussianRandomProjection(n_components=self.dim).fit_transform(X)


try:
    check_embedding(ForgetfulProjection)
except EmbeddingCheckError as error:
    print(error)

# %% [markdown]
# Two fits on the same readings must give the same images: a run's embedding is fitted
# once and shared through the cache by every job that asks for it, and a run resumed
# next week must find the one it started with. Every random draw comes from a parameter.

# %% [markdown]
# ## The plugin
#
# A plugin is a folder: the module, and a YAML under `embedding/` that names the class and
# its parameters (`${dim}` is the run's `dim`). Written here from the notebook; any folder
# on `EMBEDRL_PLUGIN_PATH` works the same, for the command line and every job of a sweep.

# %%
# %%writefile {plugin}/random_projection.py
from sklearn.random_projection import GaussianRandomProjection

from embedrl.embedding import Embedding


class RandomProjection(Embedding):
    """Readings [n, D] projected on dim random Gaussian directions, drawn from ``seed``."""

    def __init__(self, dim=2, seed=0, **kwargs):
        super().__init__(dim=dim, **kwargs)
        self.seed = seed

    def _embed(self, X):
        return GaussianRandomProjection(n_components=self.dim,
                                        random_state=self.seed).fit_transform(X)

# %%
(plugin / "embedding" / "randproj.yaml").write_text(
    "_target_: random_projection.RandomProjection\ndim: ${dim}\nseed: 0\n")
os.environ["EMBEDRL_PLUGIN_PATH"] = str(plugin.parent)
print("randproj comes from", available()["randproj"])

# %%
from random_projection import RandomProjection  # noqa: E402  (importable now: its folder is found)

pd.Series(check_embedding(RandomProjection), name="result").to_frame()

# %% [markdown]
# ## Evolve over both
#
# `embedding=randproj` is now an option like `embedding=isomap`: the same readings, the
# same policy, the same CMA-ES, the same seeds. Each condition's folder is
# `<arena>/<method>/seed0`, the app's own layout, so the report below finds them.

# %%
finals, fitted = {}, {}
for name in ("isomap", "randproj"):
    cfg = compose([f"embedding={name}", f"arena={ARENA}", f"sensors={SENSORS}", "dim=2",
                   f"runs={RUNS}", f"max_evals={MAX_EVALS}", f"collect.n_d={N_D}",
                   f"collect.pool={5 * N_D}"])
    result = evolve(cfg, work / "runs" / ARENA / cfg.method / "seed0", show_progress=False)
    finals[cfg.method] = np.array(result.best_so_far)
    fitted[cfg.method] = result.condition.embedding
    print(f"{cfg.method}: best fitness of each run", finals[cfg.method].round(4))

# %% [markdown]
# What each embedding made of the same training readings, coloured as in the paper's
# Figure 7: on the left by the direction of the nearest obstacle (where does each put the
# readings of one colour?), on the right by its distance (where do the near ones land?).

# %%
readings72 = collect_readings(cfg.collect, Physics())   # the 72-sonar readings both fitted
for method, embedding in fitted.items():
    embedding_figure(embedding.Y_, readings72, f"{method}: images of {N_D} readings")

# %% [markdown]
# ## The comparison, with the report's statistics
#
# `python -m embedrl.report FOLDER --against LABEL` tests every other condition of the
# arena against one: the rank test of the final fitness (Mann-Whitney), the probability
# that a run of one beats a run of the other with its bootstrap interval, and a log-rank
# test of the evaluations each run took to reach all five goals.

# %% language="bash"
# python -m embedrl.report $WORK/runs --against Isomap.$SENSORS.2 --no-embeddings | tail -n 4

# %%
Image(work / "runs" / "report" / f"curves_{ARENA}.png")

# %%
summary = pd.read_csv(work / "runs" / "report" / "summary.csv")
summary[["method", "runs", "final_mean", "boot_low", "boot_high", "runs_full_success", "ert"]]

# %%
against = pd.read_csv(work / "runs" / "report" / "against.csv")
against[["left", "right", "gap", "p_rank", "prob_improvement", "pi_low", "pi_high",
         "left_ert", "right_ert", "p_logrank", "verdict"]].T

# %% [markdown]
# ## What "not shown" means here
#
# A verdict of **not shown** says the tests did not reject at this budget: it is not a
# finding that the two embeddings are alike. With `RUNS` runs a side, even two sets that do
# not overlap at all give the rank test no smaller p-value than the one below, before any
# correction for the other tests of a page:

# %%
smallest = stats.rank_test(np.arange(RUNS), np.arange(RUNS) + RUNS)
print(f"{RUNS} runs against {RUNS}: the smallest two-sided rank p-value is {smallest:.3f}")
print("this comparison:", {k: round(v, 4) for k, v in stats.two_sets(
    finals[f"randproj.{SENSORS}.2"], finals[f"Isomap.{SENSORS}.2"]).items()})

# %% [markdown]
# To say more, raise `RUNS` and `MAX_EVALS` in the first cell. The paper's grid uses 20
# runs of 1,000 evaluations; [Embeddings](../embeddings/README.md) compares all seven
# built-in and example embeddings at 250. To claim two embeddings are *alike*, a test of
# equivalence with a margin stated in advance is needed, not a rank test that did not
# reject.
#
# Next: [a sweep and its report](sweep_and_report.py), the same comparison over many
# conditions at once.
