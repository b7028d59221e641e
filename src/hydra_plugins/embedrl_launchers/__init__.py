"""hydra/launcher=ray (conf/hydra/launcher/ray.yaml): Hydra's Ray launcher, with each job's
sweep folder made absolute where the sweep starts. Hydra takes launchers only from the
``hydra_plugins`` namespace: this module lives there.

A Ray worker runs in the working directory of its node's raylet, not the driver's: a relative
``hydra.sweep.dir`` (the default ``multirun/<sweep_name>``) would put every job's folder under
wherever ``ray start`` was typed, on each node. With the driver's absolute path (on a file
system every node sees) the folders land where the sweep's report and its resume look.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

try:     # the plugin's launcher class only: it imports ray when it launches, not here
    from hydra_plugins.hydra_ray_launcher.ray_launcher import RayLauncher as _HydraRayLauncher
except ImportError:          # the `cluster` extra is not installed: no such launcher here
    _HydraRayLauncher = None

if _HydraRayLauncher is not None:
    class RayLauncher(_HydraRayLauncher):
        def launch(self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int):
            sweep_dir = Path(str(self.config.hydra.sweep.dir)).resolve()
            pinned = f"hydra.sweep.dir='{sweep_dir.as_posix()}'"
            return super().launch([[*overrides, pinned] for overrides in job_overrides],
                                  initial_job_idx)
