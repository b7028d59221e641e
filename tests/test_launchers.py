"""Hydra's Ray launcher on a local instance: a file of its own, as the cluster it starts is
the suite's heaviest single test and another worker can run test_app.py beside it."""

import pytest
from test_app import TINY, run


@pytest.mark.slow
def test_ray_sweep_on_a_local_instance(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_ray_launcher")
    r = run(["-m", *TINY, "sensors=3,4", "hydra/launcher=ray",
             "+hydra.launcher.ray.init.num_cpus=2",
             "+hydra.launcher.ray.init.include_dashboard=false",
             "hydra.sweep.dir=multirun/r"], tmp_path, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    for method in ("IBP.3", "IBP.4"):
        assert (tmp_path / f"multirun/r/one_obstacle/{method}/seed0/metrics.csv").is_file()
