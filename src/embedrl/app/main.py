"""``python -m embedrl``: one experiment, or a sweep with ``-m``.

Before Hydra starts, every combination a sweep would run is composed and checked, so a bad
value is one line naming it (and what would be accepted), exit status 2, no traceback,
and nothing written.  Inside a job, the same kind of error ends that job the same way.
"""

from __future__ import annotations

import logging
import os
import shutil
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf

import embedrl.hydra_files as hydra_files
from embedrl.app.help import print_help
from embedrl.app.objective import check_objective, objective
from embedrl.config import UserError, compose, embedding_name, plain_config, run_cli
from embedrl.evolution.checkpoint import Finished, RunFolder, config_difference
from embedrl.evolution.spec import RunSpec
from embedrl.evolution.validate import check_embedding_groups, check_without_torch
from embedrl.lazy import collector_paused
from embedrl.names import in_paper_grid, is_condition
from embedrl.paths import conf_dir

log = logging.getLogger("embedrl")
hydra_files.install()   # every compose of this process (a job's, a sweep's) reads each file once

# Hydra flags that print something and run no job: nothing to check first.
_INFO_FLAGS = {"--help", "-h", "--hydra-help", "--cfg", "-c", "--info", "-i", "--version",
               "--shell-completion", "-sc", "--resolve", "--package", "-p"}


def run_experiment(cfg: DictConfig, out_dir: Path | None = None) -> float | None:
    """Evolve, then draw; returns the run's ``objective`` (what an optimizing sweeper
    maximises: ``objective.py``), None for a job outside the paper's grid."""
    name = embedding_name(cfg)
    reason = _skip_reason(cfg, name, _in_sweep())
    out_dir = Path(out_dir or HydraConfig.get().runtime.output_dir)
    if reason:
        log.info("skipped: %s", reason)
        if name != "identity":  # identity's skipped dims share the folder of its real job
            _remove_empty_job_folder(out_dir)
        return None
    spec = RunSpec.from_config(cfg)
    pictures = [out_dir / "learning_curve.png", out_dir / "trajectories.png"]
    done = _found_finished(spec, RunFolder(out_dir)) \
        if all(p.is_file() for p in pictures) else None
    if done is None:
        with collector_paused():      # the first load of the heavy libraries: lazy.py
            # lazy: the run loads torch and numba, its pictures matplotlib: --help, --cfg, a
            # bad value's line and a run found done come without them
            import torch

            from embedrl.evolution import evolve
            from embedrl.report.run_plots import write_run_pictures
        torch.set_num_threads(torch.get_num_threads())  # keep the count fixed: same numbers
        done = evolve(spec, out_dir)
        if done.generations_run or not all(p.is_file() for p in pictures):
            write_run_pictures(cfg, done)   # a run found done keeps the pictures it has
    value = objective(str(cfg.get("objective", "mean_best")), out_dir / "metrics.csv")
    log.info("%s in %s: best fitness %.4f over %d runs after %d evaluations each, %s %.4f; "
             "results in %s", cfg.method, cfg.arena.name, max(done.best_so_far),
             len(done.best_so_far), done.evaluations, cfg.get("objective", "mean_best"),
             value, out_dir)
    return value


def _found_finished(spec: RunSpec, folder: RunFolder) -> Finished | None:
    """A run its folder's ``done.json`` says has ``max_evals``, checked as ``evolve`` checks
    a folder it resumes (its config, its portable mode, its checkpoint's checksum), under the
    folder's lock; None where ``evolve`` must run or look (no such note, a larger budget, or
    a folder that is no longer the one it names).  Without torch, the checkpoint's objects or
    the embedding: a sweep started again (after a kill, or to add jobs) answers its finished
    jobs at the cost of a config check, and a refused continuation says why at once."""
    if not folder.done.is_file():
        return None
    with folder.locked():
        folder.prepare(spec.config)
        done = folder.finished()            # a damaged checkpoint: load's line, before torch
        if done is None:
            return None
        folder.check_portable(done.provenance, spec.portable)
    return done if spec.max_evals is not None and done.evaluations >= spec.max_evals \
        else None


def _remove_empty_job_folder(folder: Path) -> None:
    """Hydra makes a job's folder (``.hydra/``, the log) before the job runs; a skipped job's
    folder holds nothing else, and is removed so that a sweep leaves only real runs."""
    if not folder.is_dir() or not {p.name for p in folder.iterdir()} <= {".hydra", "embedrl.log"}:
        return
    shutil.rmtree(folder, ignore_errors=True)
    root = Path(HydraConfig.get().sweep.dir).resolve()
    parent = folder.resolve().parent
    while parent != root and root in parent.parents:   # <arena>/<method>/ left empty
        try:
            parent.rmdir()
        except OSError:
            break
        parent = parent.parent


def _in_sweep() -> bool:
    """Inside a multirun job (compose() and plain runs have no mode or RUN)."""
    if not HydraConfig.initialized():
        return False
    mode = HydraConfig.get().mode
    return mode is not None and mode.name == "MULTIRUN"


def _skip_reason(cfg: DictConfig, name: str, in_sweep: bool) -> str | None:
    """Why a job ends at once: outside the arenas its condition names (``only_arenas``),
    outside the paper's grid under ``+experiment=paper``, or a pair of a sweep's product
    (sensors=72,6 dim=2,10) that is no condition."""
    only = cfg.get("only_arenas")
    if only and cfg.arena.name not in only:
        return f"{name} runs only in {', '.join(only)} (only_arenas), not in {cfg.arena.name}"
    if cfg.get("paper_grid") and not in_paper_grid(name, cfg.sensors, cfg.dim):
        return f"{name} with {cfg.sensors} sensors and dim {cfg.dim} is not in the paper's grid"
    if in_sweep and not is_condition(name, cfg.sensors, cfg.dim):
        return f"dim {cfg.dim} > sensors {cfg.sensors} is not a condition ({name})"
    return None


@hydra.main(config_path=str(conf_dir()), config_name="config", version_base="1.3")
def app(cfg: DictConfig):
    multirun = _in_sweep()
    failed = Path(HydraConfig.get().runtime.output_dir) / "FAILED"
    try:
        result = run_experiment(cfg)
        failed.unlink(missing_ok=True)  # an earlier attempt's marker: this one got through
        return result
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        if multirun:  # the sweep goes on; the job is marked so reports can say what failed
            failed.parent.mkdir(parents=True, exist_ok=True)
            failed.write_text(f"{exc}\n")
            return None
        sys.exit(2)
    except KeyboardInterrupt:
        print("stopped: every finished generation is saved; run the same command to resume",
              file=sys.stderr)
        sys.exit(130)


# Each trial of an optimizing sweeper (Optuna, Nevergrad) gets a folder of its own, named by
# its trial number and a digest of its values (the values themselves are in its config.yaml):
# trials that draw the same values are still two trials, and no trial resumes another's run.
TRIAL_SUBDIR = ("${arena_folder:}/${method}/"
                "trial${hydra:job.num}_${digest:${hydra:job.override_dirname}}")


def check_command_line(argv: list[str]) -> list[str]:
    """Compose and validate every value a sweep would take, before Hydra runs anything.
    Returns overrides to add: the per-trial folder under an optimizing sweeper (unless the
    command names its own ``hydra.sweep.subdir``)."""
    overrides = [a for a in argv if not a.startswith("-")]
    multirun = "-m" in argv or "--multirun" in argv
    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except HydraException as exc:
        raise UserError(str(exc).strip().splitlines()[0]) from None
    groups = {p.name for p in conf_dir().iterdir() if p.is_dir()}
    for text, o in zip(overrides, parsed, strict=True):
        key = o.get_key_element().lstrip("+~")
        if key in groups and not o.is_sweep_override() and not isinstance(o.value(), str):
            options = sorted(p.stem for p in (conf_dir() / key).glob("*.yaml"))
            if key == "embedding":                   # plugins are options too
                # lazy: the registry loads the embeddings' classes, torch with them
                from embedrl.embedding import available
                options = sorted(available())
            raise UserError(f"{text}: {key} takes the name of one of its options "
                            f"({', '.join(options)})")
    base, sweeps, listed = [], [], None
    for text, o in zip(overrides, parsed, strict=True):
        if o.is_sweep_override():
            listed = listed or text
            if o.is_interval_sweep():       # an optimizer draws from it: check its ends
                interval = o.value()
                values = [str(interval.start), str(interval.end)]
            else:
                values = list(o.sweep_string_iterator())
            if o.get_key_element().lstrip("+") == "portable":
                raise UserError(f"{text}: a process is pinned when it starts, so portable is "
                                "not swept; run one sweep with portable=true and one with "
                                "portable=false")
            sweeps.append((o.get_key_element(), values))
            base.append(f"{o.get_key_element()}={values[0]}")
        else:
            base.append(text)
    # the base, then each swept value alone (with what it changed from the base)
    variants = [(base, None)] + [
        ([f"{key}={v}" if b.split("=")[0] == key else b for b in base], (key, v, values[0]))
        for key, values in sweeps for v in values[1:]]
    base_job, optimizing, checked = None, False, []
    for overrides_, change in variants:
        cfg = compose(overrides_, keep_hydra=True)
        # an experiment may sweep without -m (hydra.mode: MULTIRUN, the sweeper's own params)
        sweeping = multirun or str(cfg.hydra.get("mode")) == "RunMode.MULTIRUN"
        if listed and not sweeping:
            raise UserError(f"{listed}: a list of values needs -m (multirun)")
        optimizing = sweeping and _optimizing(cfg)
        name = cfg.hydra.runtime.choices.get("embedding")
        if _skip_reason(cfg, name, sweeping):  # the job would end at once: nothing to check
            continue
        config = plain_config(cfg)
        check_without_torch(config, name)
        checked.append((config, name))
        check_objective(cfg)
        _check_writable(Path(cfg.hydra.sweep.dir if sweeping else cfg.hydra.run.dir))
        if sweeping and not optimizing:     # an optimizer's trials each have a folder
            job = _folder_and_config(cfg)
            if change is None:
                base_job = job
            elif base_job is not None:
                _check_not_shared(base_job, job, *change)
    for job, name in checked:   # then what loads the embeddings' classes (and torch)
        check_embedding_groups(job, name)
    own_subdir = any(o.get_key_element() == "hydra.sweep.subdir" for o in parsed)
    if optimizing and not own_subdir and "job.num" not in _unresolved_subdir(cfg):
        return [f"hydra.sweep.subdir='{TRIAL_SUBDIR}'"]
    return []


def _optimizing(cfg: DictConfig) -> bool:
    """Whether the composed sweeper chooses its jobs' values itself (Optuna, Nevergrad...):
    anything but Hydra's basic sweeper, which enumerates them."""
    target = str(cfg.hydra.sweeper.get("_target_", ""))
    return bool(target) and not target.endswith("BasicSweeper")


def _unresolved_subdir(cfg: DictConfig) -> str:
    """hydra.sweep.subdir as written (an experiment may name its trials' folders itself)."""
    return str(OmegaConf.to_container(cfg.hydra.sweep, resolve=False).get("subdir", ""))


def _folder_and_config(cfg: DictConfig) -> tuple[Path, dict]:
    return Path(cfg.hydra.sweep.dir) / str(cfg.hydra.sweep.subdir), plain_config(cfg)


def _check_not_shared(base_job, job, key: str, value: str, base_value: str) -> None:
    """Two jobs of a sweep that land in one folder must be the same run (identity over
    dims, a larger max_evals); otherwise the second would be refused mid-sweep."""
    (folder, config), (base_folder, base_config) = job, base_job
    if folder == base_folder and config_difference(base_config, config):
        raise UserError(
            f"{key}={base_value} and {key}={value} would write to the same folder {folder}, "
            f"whose name does not show {key}; put it in the name: "
            "hydra.sweep.subdir='${arena_folder:}/"
            f"${{method}}/{key}_${{{key}}}/seed${{seed}}'")


def _check_writable(folder: Path) -> None:
    probe = folder
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
        raise UserError(f"output folder {folder} cannot be created ({probe} is not a writable "
                        "folder); choose another with hydra.run.dir=PATH "
                        "(hydra.sweep.dir=PATH with -m)")


def cli(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and all(a in ("--help", "-h") for a in argv):
        print_help("config")
        return 0
    if not _INFO_FLAGS.intersection(a.split("=")[0] for a in argv):
        added: list[str] = []
        status = run_cli(lambda a: added.extend(check_command_line(a)), argv)
        if status:
            return status
        sys.argv = [sys.argv[0], *argv, *added]      # Hydra reads its overrides from argv
    app()
    return 0
