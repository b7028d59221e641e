# Hydra's Optuna sweeper with its study in a SQLite file in the sweep folder: a sweep stopped
# (even by SIGKILL) and started again with the same command keeps its finished trials and runs
# the interrupted ones again (src/hydra_plugins/embedrl_sweepers).  Needs the `tune` extra.
defaults:
  - optuna
  - _self_

_target_: hydra_plugins.embedrl_sweepers.ResumableOptunaSweeper
storage: sqlite:///${hydra.sweep.dir}/optuna.db
study_name: ${sweep_name}
direction: maximize
n_jobs: 1
