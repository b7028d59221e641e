"""``python -m embedrl.rl embedding=isomap sensors=72 dim=2 arena=one_obstacle``: PPO on the
paper's robots (``rl/ppo.py``), written like an evolution run so that the report draws its
curves beside CMA-ES's: ``metrics.csv`` with the same columns (``evaluations`` counts the
training episodes / 5, the fitness is the deterministic policy's, measured as CMA-ES's;
``robot_steps`` the frames so far), a checkpoint after every measurement.

A stopped run resumes from its last measurement: the networks, the optimizer, the counters
and torch's generator are restored; the episodes in flight at the stop are not (a new batch
starts from the five starts), so a resumed run is not the bytes of one never stopped, as an
evolution run is.
"""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
from hydra import compose, initialize_config_dir
from hydra.core.hydra_config import HydraConfig
from hydra.core.hydra_config import HydraConfig as H
from hydra.errors import HydraException
from omegaconf import DictConfig

import embedrl.hydra_files as hydra_files
from embedrl.app.help import print_help
from embedrl.config import UserError, plain_config, run_cli
from embedrl.evolution.validate import check_embedding_groups, check_without_torch
from embedrl.lazy import collector_paused
from embedrl.paths import conf_dir
from embedrl.rl.validate import validate_rl

hydra_files.install()   # every compose of this process reads each config file once


@hydra.main(config_path=str(conf_dir()), config_name="ppo", version_base="1.3")
def app(cfg: DictConfig):
    with collector_paused():          # the first load of the heavy libraries: lazy.py
        # lazy: the job's modules load torch and torchrl; --help and a bad value's line come
        # without them
        import torch

        from embedrl.rl.run import train
    try:
        torch.set_num_threads(torch.get_num_threads())
        return train(cfg, Path(HydraConfig.get().runtime.output_dir))
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("stopped: the last measurement is saved; run the same command to resume",
              file=sys.stderr)
        sys.exit(130)


def check_command_line(argv: list[str]) -> None:
    """Bad values before Hydra starts: one line, exit status 2, nothing written."""
    overrides = [a for a in argv if not a.startswith("-")]
    try:
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = compose(config_name="ppo", overrides=overrides, return_hydra_config=True)
    except HydraException as exc:
        raise UserError(str(exc).strip().splitlines()[0]) from None
    H.instance().set_config(cfg)
    name = cfg.hydra.runtime.choices.get("embedding")
    config = plain_config(cfg)
    check_without_torch(config, name)
    validate_rl(cfg)
    check_embedding_groups(config, name)


def cli(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and all(a in ("--help", "-h") for a in argv):
        print_help("ppo")
        return 0
    if "-m" not in argv and "--multirun" not in argv and not {"--help", "-h", "--cfg", "-c"} \
            .intersection(a.split("=")[0] for a in argv):
        status = run_cli(check_command_line, argv)
        if status:
            return status
    app()
    return 0


if __name__ == "__main__":
    sys.exit(cli())
