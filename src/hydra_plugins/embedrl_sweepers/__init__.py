"""Hydra's Optuna sweeper, made to survive a kill (``hydra/sweeper=optuna_resumable``).

Hydra takes sweepers only from the ``hydra_plugins`` namespace: this module lives there.

The plugin keeps its study in Optuna's RDB storage when given one, but started again it
runs ``n_trials`` more on top of the old ones, and a trial that was running when the sweep
was killed stays RUNNING forever.  This sweeper, before handing over to the plugin:

- counts the study's finished trials and runs only what is left of ``n_trials``;
- marks the trials that were running as failed and queues their values again, so each is
  run once more, in a folder of its own (a new job number: the interrupted run is not
  resumed half way);
- numbers the new jobs after the study's trials, so their folders never meet the old ones.

Why not subclass less: the plugin's sweep loop asks, launches and tells in one method;
only what happens before it differs here.
"""

from __future__ import annotations

import logging
from pathlib import Path

try:
    from hydra_plugins.hydra_optuna_sweeper.optuna_sweeper import OptunaSweeper
except ImportError:          # the `tune` extra is not installed: no such sweeper here
    OptunaSweeper = None

log = logging.getLogger("embedrl")

_REQUEUED = "embedrl_requeued"


class _Resumable:
    def sweep(self, arguments: list[str]) -> None:
        import optuna
        from optuna.trial import TrialState

        impl = self.sweeper
        Path(impl.config.hydra.sweep.dir).mkdir(parents=True, exist_ok=True)
        try:
            study = optuna.load_study(study_name=impl.study_name, storage=impl.storage)
        except KeyError:                                  # no such study yet: a fresh start
            return impl.sweep(arguments)
        trials = study.get_trials(deepcopy=False)
        finished = [t for t in trials if t.state in (TrialState.COMPLETE, TrialState.PRUNED)
                    or (t.state == TrialState.FAIL and not t.system_attrs.get(_REQUEUED))]
        interrupted = [t for t in trials if t.state == TrialState.RUNNING]
        for trial in interrupted:
            study._storage.set_trial_system_attr(trial._trial_id, _REQUEUED, True)
            study._storage.set_trial_state(trial._trial_id, TrialState.FAIL)
            study.enqueue_trial(trial.params)
        impl.n_trials = max(0, impl.n_trials - len(finished))
        impl.job_idx = len(trials)
        log.info("resuming study %s: %d trials finished, %d interrupted (run again), %d to go",
                 impl.study_name, len(finished), len(interrupted), impl.n_trials)
        if impl.n_trials:
            return impl.sweep(arguments)
        log.info("study %s is complete", impl.study_name)


if OptunaSweeper is not None:
    class ResumableOptunaSweeper(_Resumable, OptunaSweeper):
        """``hydra/sweeper=optuna_resumable`` (conf/hydra/sweeper/optuna_resumable.yaml)."""
