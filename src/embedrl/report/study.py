"""``python -m embedrl.report.study SWEEP_FOLDER --out DIR``: Optuna's own figures of a
study kept by ``hydra/sweeper=optuna_resumable`` (``SWEEP_FOLDER/optuna.db``): the
optimization history, the parameters' importances and a slice plot per parameter (Optuna's
matplotlib visualisations), and ``trials.md``, every trial with its values.

Importances: Optuna's default evaluator (fANOVA) fails on optuna 2.10 with this numpy;
the mean decrease in impurity of a random forest (``MeanDecreaseImpurityImportanceEvaluator``,
Optuna's other evaluator) serves instead."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from embedrl.config import UserError, run_cli
from embedrl.report import tables


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(prog="python -m embedrl.report.study", description=__doc__)
    ap.add_argument("folder", type=Path, help="a sweep folder holding optuna.db")
    ap.add_argument("--out", type=Path, help="where to write (default FOLDER/study)")
    ap.add_argument("--study", default=None, help="the study's name (default: the only one)")
    args = ap.parse_args(argv)
    db = args.folder / "optuna.db"
    if not db.is_file():
        raise UserError(f"{db} not found: a study kept by hydra/sweeper=optuna_resumable")
    # lazy: matplotlib, loaded only here
    import matplotlib
    matplotlib.use("Agg")
    if not hasattr(matplotlib.cm, "get_cmap"):
        # optuna 2.10's importance plot calls matplotlib.cm.get_cmap, gone since matplotlib
        # 3.9; the registry's lookup is the same function
        matplotlib.cm.get_cmap = matplotlib.colormaps.get_cmap
    # lazy: optuna comes with the tune extra
    import optuna
    from optuna.importance import MeanDecreaseImpurityImportanceEvaluator
    from optuna.visualization import matplotlib as ovm

    # lazy: report.draw loads matplotlib, torch; this module does not
    from embedrl.report.draw import save
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    storage = f"sqlite:///{db}"
    names = [s.study_name for s in optuna.get_all_study_summaries(storage)]
    name = args.study or (names[0] if len(names) == 1 else None)
    if name not in names:
        raise UserError(f"{db} holds studies {', '.join(names)}: choose one with --study")
    study = optuna.load_study(study_name=name, storage=storage)
    out = args.out or args.folder / "study"
    out.mkdir(parents=True, exist_ok=True)
    figures = {
        "optimization_history": ovm.plot_optimization_history(study).figure,
        "param_importances": ovm.plot_param_importances(
            study, evaluator=MeanDecreaseImpurityImportanceEvaluator(seed=0)).figure,
        "slice": ovm.plot_slice(study)[0].figure}
    for stem, fig in figures.items():
        fig.set_size_inches(max(fig.get_size_inches()[0], 8), fig.get_size_inches()[1])
        if stem != "slice":                 # the slice plot's colour bar has a place of its own
            fig.tight_layout()
        save(fig, out / f"{stem}.png")
    trials = [t for t in study.trials if t.value is not None]
    params = sorted({p for t in trials for p in t.params})
    rows = [[str(t.number), tables.num(t.value, ".4f")] + [
        tables.num(t.params.get(p), ".4g") if isinstance(t.params.get(p), float)
        else str(t.params.get(p, tables.MISSING_MD)) for p in params]
        for t in sorted(trials, key=lambda t: -t.value)]
    (out / "trials.md").write_text(tables.markdown(["trial", "value", *params], rows))
    print(f"wrote {out}: optimization_history.png, param_importances.png, slice.png, trials.md "
          f"({len(trials)} trials, best {study.best_value:.4f} {study.best_params})")


if __name__ == "__main__":
    sys.exit(run_cli(main))
