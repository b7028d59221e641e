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
# # A sweep and its report
#
# The paper's second finding: in the arena with one obstacle, Isomap's 2-dim inputs learn,
# and an IBP over many raw sonars lags behind. This notebook sweeps a corner of that
# comparison with Hydra's multirun (two sensor counts, raw and reduced: four conditions),
# reads the folders it writes, reports them with `python -m embedrl.report`, and continues
# the sweep to a larger budget. Every cell that starts a process is the command you would
# type in a terminal.

# %% tags=["parameters"]
SENSORS = "24,12"       # the sweep's sensor counts (the paper: 72, 24, 12, 6, 4, 3)
RUNS = 3                # runs of each condition (the paper: 20)
MAX_EVALS = 24          # evaluations a run in the first round (the paper: about 1,000)
MORE_EVALS = 48         # the budget the second round continues to
JOBS = 2                # processes of the joblib launcher
WORK = None             # a folder to keep the sweep in (None: a fresh temporary one)

# %%
import embedrl  # noqa: F401  (first: it pins the libraries' code paths before they load)

import os
import sys
import tempfile
from pathlib import Path

import pandas as pd
from IPython.display import Image

work = Path(WORK) if WORK else Path(tempfile.mkdtemp(prefix="embedrl-sweep-"))
# the shell cells run `python` (this notebook's own) with the parameters above
os.environ["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"
os.environ.update(WORK=str(work), SENSORS=SENSORS, RUNS=str(RUNS), MAX_EVALS=str(MAX_EVALS),
                  MORE_EVALS=str(MORE_EVALS), JOBS=str(JOBS))
print("the sweep goes to", work / "sweep")

# %% [markdown]
# ## The sweep
#
# `-m` makes every comma list a sweep axis: here 2 embeddings (`identity` is no
# reduction, the paper's IBP.j) times the sensor counts. `hydra/launcher=joblib` runs the
# jobs as local processes; `hydra/launcher=submitit_slurm` or `ray` send the same jobs to
# a cluster ([cluster](../cluster.md)). Each job's folder is named by its condition.

# %% language="bash"
# python -m embedrl -m embedding=identity,isomap sensors=$SENSORS dim=2 arena=one_obstacle \
#     runs=$RUNS max_evals=$MAX_EVALS hydra/launcher=joblib hydra.launcher.n_jobs=$JOBS \
#     hydra.sweep.dir=$WORK/sweep

# %% [markdown]
# ## Its folders
#
# `<arena>/<method>/seed<seed>/`, one a condition: the config it ran, the metrics of each
# generation, the fitness of every genome evaluated, the best genomes and a checkpoint
# ([run folders](../run_folders.md)).

# %%
for folder in sorted((work / "sweep").glob("*/*/seed*")):
    files = sorted(p.name for p in folder.iterdir())
    print(folder.relative_to(work / "sweep"), " ", " ".join(files))

# %%
metrics = pd.read_csv(work / "sweep" / "one_obstacle" / "Isomap.24.2" / "seed0" / "metrics.csv")
metrics.head()

# %% [markdown]
# ## The report
#
# `python -m embedrl.report FOLDER` finds every run folder under it and writes into
# `FOLDER/report/`: the learning curves, `summary.csv` (a row a condition), and
# `contrasts.csv`, each of the paper's findings that the folder's conditions can test,
# with its verdict ([reports](../reports.md)).

# %% language="bash"
# python -m embedrl.report $WORK/sweep --no-embeddings | tail -n 1

# %%
report = work / "sweep" / "report"
summary = pd.read_csv(report / "summary.csv")
summary[["method", "runs", "evaluations", "final_mean", "boot_low", "boot_high",
         "runs_full_success", "ert", "ert_low", "ert_high"]]

# %%
Image(report / "curves_one_obstacle.png")

# %% [markdown]
# Each contrast pools the runs of a set of conditions and tests the direction the paper
# states (here: the raw sonars `below` the 2-dim reductions). The final fitness is
# compared by a rank test, the time to reach all five goals by a log-rank test; the
# p-values of the file are adjusted together by Holm's method. **not shown** means no test
# rejected at this budget: it is not evidence that the sets are alike.

# %%
contrasts = pd.read_csv(report / "contrasts.csv")
contrasts[["left", "right", "left_runs", "right_runs", "left_mean", "right_mean", "p_holm",
           "left_ert", "right_ert", "p_logrank_holm", "verdict"]]

# %% [markdown]
# The time to learn, as Kaplan-Meier curves: the share of runs still without a policy
# that reaches all five goals, against the evaluations spent (a run that never got there
# is censored at its budget).

# %%
Image(report / "km_one_obstacle.png")

# %% [markdown]
# ## A larger budget continues the sweep
#
# The same command with a larger `max_evals` finds every folder again and continues each
# run from its checkpoint: the first `MAX_EVALS` evaluations are not run again, and each
# run ends as it would have, run to `MORE_EVALS` at once ([run folders](../run_folders.md)).
# The report's command, run again, then reads the longer runs.

# %% language="bash"
# python -m embedrl -m embedding=identity,isomap sensors=$SENSORS dim=2 arena=one_obstacle \
#     runs=$RUNS max_evals=$MORE_EVALS hydra/launcher=joblib hydra.launcher.n_jobs=$JOBS \
#     hydra.sweep.dir=$WORK/sweep

# %%
rounds = []
for folder in sorted((work / "sweep").glob("*/*/seed*")):
    runs = pd.read_csv(folder / "metrics.csv").groupby("run")   # a row a run and generation
    last, goals = runs.last(), runs.successes.max()
    rounds.append({"method": folder.parent.name, "evaluations": last.evaluations.min(),
                   "mean best so far": last.best_so_far.mean().round(4),
                   "runs that reached 5 of 5": f"{(goals == 5).sum()}/{len(goals)}"})
pd.DataFrame(rounds)

# %% [markdown]
# ## Where next
#
# - The paper's grid: `python -m embedrl +experiment=paper` is 3 arenas x 28 methods x 20
#   runs, the sweep above at full size; its committed rounds and findings:
#   [the paper reproduced](../paper/report.md) and [its findings](../paper/findings.md).
# - On a cluster: the same sweep through Slurm or Ray, with a cache every node shares:
#   [cluster](../cluster.md).
# - What every column of the report means: [reports](../reports.md).
