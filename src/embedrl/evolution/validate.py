"""A composed config checked before any work starts: the top-level keys here, each group by
the component that defines it.  A bad value is a UserError that names it (one line, exit
status 2, no traceback)."""

from __future__ import annotations

from omegaconf import DictConfig, OmegaConf

from embedrl import portable
from embedrl.config import UserError, check_integer


def validate(cfg: DictConfig, embedding: str | None = None) -> None:
    """``embedding``: the chosen option; identity ignores ``dim`` (it keeps every sensor)."""
    from embedrl.sim.sonar import N_SENSORS_FULL, check_sensors

    # collect.sensors is checked here, not in check_collect: sensors is checked against it
    full = OmegaConf.select(cfg, "collect.sensors", default=N_SENSORS_FULL)
    check_integer("collect.sensors", full, low=1)
    sensors = cfg.get("sensors")
    check_sensors(sensors, full, None if full == N_SENSORS_FULL else "collect.sensors")
    dim = cfg.get("dim")
    top = full if embedding == "identity" else sensors
    if isinstance(dim, bool) or not isinstance(dim, int) or not 1 <= dim <= top:
        raise UserError(f"dim = {dim!r}: expected an integer from 1 to sensors = {sensors}")
    for key in ("runs", "max_evals"):
        if key in cfg:
            check_integer(key, cfg.get(key))
    if "seed" in cfg:
        check_integer("seed", cfg.get("seed"), low=0)
    for key in ("paper_grid", "portable"):
        if not isinstance(cfg.get(key, False), bool):
            raise UserError(f"{key} = {cfg.get(key)!r}: expected true or false")
    # a config that has the key (the app's; rl's has none) asks for this process's mode
    refused = portable.check(cfg.portable) if "portable" in cfg else None
    if refused:
        raise UserError(refused)
    _check_device(str(cfg.get("device", "cpu")))
    _check_groups(cfg, sensors)


def _check_device(device: str) -> None:
    import torch
    try:
        dev = torch.device(device)
    except RuntimeError:
        raise UserError(f"device = {device!r}: expected cpu or cuda (cuda:N)") from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise UserError(f"device = {device!r}: CUDA is not available here; use device=cpu")
    if dev.type not in ("cpu", "cuda"):
        raise UserError(f"device = {device!r}: expected cpu or cuda (cuda:N)")


def _check_groups(cfg: DictConfig, sensors: int) -> None:
    if "sim" in cfg:
        from embedrl.sim import Physics
        try:
            Physics(**OmegaConf.to_container(cfg.sim, resolve=True))
        except TypeError as exc:
            raise UserError(f"sim: {exc}") from None
    if "arena" in cfg and "obstacles" in cfg.arena:   # a generated world: its keys, no draw
        from embedrl.sim.generate import WorldSpec
        WorldSpec.from_dict(OmegaConf.to_container(cfg.arena, resolve=True))
    allocation = False
    if "policy" in cfg:
        from embedrl.policy import check_policy
        allocation = check_policy(cfg.policy) == "allocation"
    if "es" in cfg:
        from embedrl.evolution.optimizers import make_optimizer
        make_optimizer(cfg.es)                    # no work: checks its keys
    if "collect" in cfg:
        from embedrl.embedding.collect import check_collect
        check_collect(cfg.collect)
    emb = None
    if "embedding" in cfg and not allocation:     # an allocation reads raw readings
        from embedrl.embedding.stage import build_embedding
        emb = build_embedding(cfg)          # no fit: checks the parameters only
        emb._check_params(sensors)
        if "collect" in cfg:                # and against the readings it will be fitted on
            emb.check_readings(int(cfg.collect.n_d), "collect.n_d")
    if "online" in cfg:
        from embedrl.evolution.online import check_online
        check_online(cfg, emb)
    if "faults" in cfg:
        from embedrl.sim.faults import faults_of
        faults_of(cfg).check_sensors(int(cfg.policy.k) if allocation else sensors)
    if "logger" in cfg:
        from embedrl.evolution.loggers import check_logger
        check_logger(cfg.logger)
    if "engine" in cfg:
        from embedrl.evolution.engine import check_engine
        check_engine(cfg, emb, allocation)
