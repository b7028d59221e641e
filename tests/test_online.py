"""Online embedding (``online=align|raw``): refits that repeat, resume, and move images less
when aligned."""

import csv

import pytest

from embedrl.config import compose
from embedrl.evolution import evolve

ONLINE = ["arena=one_obstacle", "embedding=isomap", "sensors=12", "dim=2", "runs=2",
          "es.popsize=4", "max_evals=12", "sim.max_steps=400", "collect.pool=3000",
          "collect.n_d=300", "online.every=1", "online.fresh=60"]


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("mode", ["align", "raw"])
def test_refits_repeat_and_resume(tmp_path, mode):
    over = [f"online={mode}", *ONLINE]
    evolve(compose(over), tmp_path / "a", show_progress=False)
    evolve(compose(over), tmp_path / "b", show_progress=False)
    for name in ("metrics.csv", "online.csv", "best_genomes.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    refits = rows(tmp_path / "a/online.csv")
    assert len(refits) == 2 * 3                         # 2 runs x 3 generations
    for r in refits:
        before, after = float(r["moved_before"]), float(r["moved_after"])
        assert before > 0
        if mode == "align":      # least squares on the shared images: never further away
            assert after <= before + 1e-12
        else:
            assert after == pytest.approx(before) and float(r["scale"]) == 1.0
    # stopped after 2 generations, then continued: the checkpoint holds each run's embedding
    short = [o if not o.startswith("max_evals") else "max_evals=8" for o in over]
    evolve(compose(short), tmp_path / "c", show_progress=False)
    evolve(compose(over), tmp_path / "c", show_progress=False)
    for name in ("metrics.csv", "online.csv"):
        assert (tmp_path / "c" / name).read_bytes() == (tmp_path / "a" / name).read_bytes()
    assert compose(over).method == f"Isomap.12.2+{mode}"


def test_a_finished_online_run_without_its_checkpoint_is_finished_not_failed(tmp_path):
    from embedrl.config import UserError
    over = ["online=align", *ONLINE]
    first = evolve(compose(over), tmp_path / "a", show_progress=False)
    before = (tmp_path / "a" / "best_genomes.csv").read_bytes()
    (tmp_path / "a" / "checkpoint.pkl").unlink()            # a committed round keeps none
    again = evolve(compose(over), tmp_path / "a", show_progress=False)
    assert again.generations_run == 0 and again.evaluations == first.evaluations
    assert list(again.best_so_far) == list(first.best_so_far)
    assert (tmp_path / "a" / "best_genomes.csv").read_bytes() == before
    # to go on it would need the refitted embeddings: a one-line error, not a wrong run
    longer = [o if not o.startswith("max_evals") else "max_evals=16" for o in over]
    with pytest.raises(UserError, match="no checkpoint.pkl.*cannot be continued"):
        evolve(compose(longer), tmp_path / "a", show_progress=False)


def test_online_experiment_composes():
    cfg = compose(["+experiment=online"], keep_hydra=True)
    params = cfg.hydra.sweeper.params
    assert params.online == "off,align,raw" and params.sensors == "72,24"
    assert cfg.runs == 20 and cfg.method == "Isomap.72.2"
    assert compose(["online=off", "online.every=0"]).method == "Isomap.72.2"   # unused when off
