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
# # Your first robot
#
# A robot with 72 sonars has to cross an arena to a goal line on the left without bumping
# into anything. Its readings are squeezed to 2 numbers by Isomap, an Instance-Based Policy
# (IBP) turns those 2 numbers into a turn, and CMA-ES evolves the policy. This notebook
# goes through each stage by hand, then runs the whole of it as one command.
#
# It runs in a minute or so on a laptop's CPU at the budgets below. The paper's runs are
# 1,000 evaluations of 20 runs each; raise the budgets here and everything below follows.
#
# The notebook is kept as a text file, `docs/tutorials/first_robot.py` (jupytext's percent
# format). Jupyter with jupytext opens it as a notebook; `jupytext --to ipynb
# docs/tutorials/first_robot.py` (the `docs` extra has jupytext) makes an `.ipynb` of it for
# any notebook editor; or read it in the site, run by its build.

# %% tags=["parameters"]
ARENA = "two_obstacles"   # conf/arena/: empty, one_obstacle, two_obstacles, or a YAML path
SENSORS = 72              # sonars the policy sees (a divisor of 72)
N_D = 1000                # training readings of the embedding (the paper: 3,000)
RUNS = 2                  # independent CMA-ES runs (the paper: 20)
MAX_EVALS = 48            # fitness evaluations a run (the paper: about 1,000)
SEED = 1                  # run r draws from SeedSequence(SEED).spawn(RUNS)[r]
WORK = None               # a folder to keep the runs in (None: a fresh temporary one)

# %% [markdown]
# `embedrl` is imported first: it pins numpy's, torch's and numba's code paths before they
# load, so that this notebook gives the same numbers on any x86-64 machine
# ([reproducibility](../reproducibility.md)).

# %%
import embedrl  # noqa: F401  (first: see above)

import base64
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import torch
from IPython.display import HTML

from embedrl.config import compose
from embedrl.embedding import make_embedding
from embedrl.embedding.collect import collect_readings, readings_for
from embedrl.evolution.loop import evolve
from embedrl.report.animate import write_animation
from embedrl.report.draw import arena_figure
from embedrl.report.embedding_plot import embedding_figure
from embedrl.report.run_plots import best_policy_figure, learning_curve_figure, read_metrics
from embedrl.sim import Arena, Physics, cast_sonar

work = Path(WORK) if WORK else Path(tempfile.mkdtemp(prefix="embedrl-first-robot-"))
# the shell cells at the end run `python` (this notebook's own) with the parameters above
os.environ["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"
os.environ.update(WORK=str(work), ARENA=ARENA, SENSORS=str(SENSORS), N_D=str(N_D),
                  RUNS=str(RUNS), MAX_EVALS=str(MAX_EVALS), SEED=str(SEED))
print("runs go to", work)

# %% [markdown]
# ## The arena and its sonars
#
# An arena is a YAML file of rectangles, a goal line `goal_x` and five start poses
# (`conf/arena/`). Each robot below sits at a start pose; its rays are orange where a sonar
# sees an obstacle within 1.5 m, grey where it sees nothing.

# %%
arena = Arena.load(ARENA)
print(f"{len(arena.rects)} rectangles, goal at x <= {arena.goal_x} m, "
      f"starts (x, y, heading):\n{arena.starts}")
arena_figure(arena, sensors=SENSORS, title=f"'{ARENA}' with {SENSORS} sonars at its starts");

# %% [markdown]
# `cast_sonar` is the batched ray caster the whole simulator is built on: any number of
# poses at once, one distance a sonar in metres from the robot's body (1.5: nothing seen).

# %%
starts = arena.starts
readings = cast_sonar(arena, starts[:, :2], starts[:, 2], SENSORS)
print("readings", tuple(readings.shape), "in metres; sonars that fire at each start:",
      (readings < 1.5).sum(dim=1).tolist())

# %% [markdown]
# ## Stage 1: readings, and an embedding of them
#
# Before any learning, a robot wanders at random in the `collect` arena; readings where
# no sonar fires are dropped, and `N_D` of the rest are kept. The composed config holds
# every setting of a run (`python -m embedrl --cfg job` prints the same); the
# readings are cached on disk, keyed by what made them.

# %%
cfg = compose([f"arena={ARENA}", f"sensors={SENSORS}", "dim=2", f"runs={RUNS}",
               f"max_evals={MAX_EVALS}", f"seed={SEED}", f"collect.n_d={N_D}",
               f"collect.pool={5 * N_D}"])
physics = Physics()
readings72 = collect_readings(cfg.collect, physics)      # [N_D, 72], scaled to [0, 1]
training = readings_for(readings72, SENSORS)             # the same readings, SENSORS sonars
print("training readings", tuple(training.shape))

# %% [markdown]
# Isomap squeezes each reading to 2 numbers. Readings that see an obstacle in the same
# direction should land near each other: the left panel colours each image by the
# direction of the nearest obstacle, the right one by its distance (the paper's Figure 7).

# %%
isomap = make_embedding("isomap", dim=2).fit(training)
embedding_figure(isomap.Y_, readings72, f"Isomap {SENSORS} -> 2 of {N_D} readings");

# %% [markdown]
# A new reading is translated onto the fitted images by the paper's line projection
# between its two nearest training readings: `transform` takes `[B, SENSORS]` and gives
# `[B, 2]` in about [0, 1].

# %%
print(isomap.transform(readings / physics.max_range))

# %% [markdown]
# ## Stage 2: evolve a policy
#
# `evolve` runs `RUNS` CMA-ES runs in lockstep; each generation, every genome of every run
# drives the robot from the five starts in one batch of the simulator. A run's fitness is
# about 0.1 for each start from which it reaches the goal, plus a share for how near it
# came. The folder holds everything of the run ([run folders](../run_folders.md)); the
# same call on it again returns at once, or continues it to a larger `max_evals`.
#
# At this budget a run's luck counts for much: under one seed a run starts low and climbs,
# under another it finds every goal in its first generation, or never. What the paper's
# findings rest on is 20 runs of 1,000 evaluations a condition
# ([the paper reproduced](../paper/report.md)).

# %%
result = evolve(cfg, work / "first_robot", show_progress=False)
print(f"{result.generations} generations, {result.evaluations} evaluations a run; "
      "best fitness of each run:", [round(f, 4) for f in result.best_so_far])

# %%
metrics = read_metrics(result.folder.metrics)      # run -> column -> one value a generation
for run, columns in metrics.items():
    print(f"run {run}: best {columns['best_so_far'][0]:.4f} after the first generation, "
          f"{columns['best_so_far'][-1]:.4f} after the last")
learning_curve_figure(metrics, f"{cfg.method} in '{ARENA}'");

# %% [markdown]
# The best genome's five episodes, one path each; a circle marks where each ended.

# %%
best = int(np.argmax(result.best_so_far))
genome = torch.as_tensor(result.best_genome[best][None], dtype=torch.float32)
condition = result.condition
episodes = condition.evaluate(genome, record=True)
best_policy_figure(episodes, condition.arena, condition.physics, condition.policy, genome,
                   cfg.method, best);

# %% [markdown]
# And as an animation: the rays, the active instance of the policy and the turn it gives.

# %%
gif = write_animation(condition, genome, work / "best_policy.gif", cfg.method, fps=10,
                      dpi=40, max_frames=40)
HTML(f'<img src="data:image/gif;base64,{base64.b64encode(gif.read_bytes()).decode()}">')

# %% [markdown]
# ## The same from the command line
#
# Everything above is one command; `--cfg job` shows the composed config without running.
# The app writes the run folder and its pictures under `outputs/` (here under `work`),
# and the same command again resumes it.

# %% language="bash"
# python -m embedrl --help | head -n 12

# %% [markdown]
# The run of `evolve` above, as a command (`$WORK` and the budgets are this notebook's
# parameters, set in its first cell):

# %% language="bash"
# python -m embedrl arena=$ARENA sensors=$SENSORS runs=$RUNS max_evals=$MAX_EVALS seed=$SEED \
#     collect.n_d=$N_D collect.pool=$((5 * N_D)) hydra.run.dir=$WORK/cli
# ls $WORK/cli

# %% [markdown]
# The command line's folder holds the same numbers as `evolve`'s above: same seed, same
# config, same bytes.

# %%
same = (work / "cli" / "fitness.npy").read_bytes() == result.folder.fitness.read_bytes()
print("the same fitness record:", same)
assert same

# %% [markdown]
# ## Where next
#
# - [Your own embedding](your_own_embedding.py): a plugin class, checked and compared
#   with Isomap.
# - [A sweep and its report](sweep_and_report.py): many conditions at once, and the
#   statistics of the comparison.
