"""The evolution loop end to end (Hydra's compose API), determinism, kill and resume."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from embedrl.app.main import run_experiment
from embedrl.config import UserError, compose
from embedrl.evolution import evolve

# Small and fast: 6 sonars without reduction, short episodes.
QUICK = ["arena=one_obstacle", "embedding=identity", "sensors=6", "runs=2", "max_evals=42",
         "sim.max_steps=600", "collect.pool=3000", "collect.n_d=400"]


def test_short_run_end_to_end(tmp_path):
    cfg = compose(QUICK)
    summary = run_experiment(cfg, tmp_path / "run")
    run = tmp_path / "run"
    for name in ("metrics.csv", "best_genomes.csv", "config.yaml", "checkpoint.pkl",
                 "learning_curve.png", "trajectories.png"):
        assert (run / name).is_file(), name
    lines = (run / "metrics.csv").read_text().splitlines()
    assert lines[0] == "run,generation,evaluations,best,mean,worst,best_so_far,sigma,successes"
    rows = [ln.split(",") for ln in lines[1:]]
    # popsize 4 + floor(3 ln 35) = 14: three generations of two runs reach 42 evaluations
    assert len(rows) == 6 and [r[2] for r in rows] == ["14", "14", "28", "28", "42", "42"]
    for r in rows:
        best, mean, worst, best_so_far = map(float, r[3:7])
        assert worst <= mean <= best <= best_so_far <= 5 * 1.1  # 0.1 + 1/T per goal
        assert 0 <= int(r[8]) <= 5
    # best_so_far never decreases and the genome file holds it
    for run_id in ("0", "1"):
        bsf = [float(r[6]) for r in rows if r[0] == run_id]
        assert bsf == sorted(bsf)
    genomes = (run / "best_genomes.csv").read_text().splitlines()
    assert len(genomes) == 3 and len(genomes[1].split(",")) == 2 + 35
    # what an optimizing sweeper maximises: the mean over runs of their best fitness
    final = {r[0]: float(r[6]) for r in rows if r[1] == "3"}
    assert summary == sum(final.values()) / 2


def test_same_seed_same_bytes_other_seed_differs(tmp_path):
    a = evolve(compose(QUICK), tmp_path / "a", show_progress=False)
    b = evolve(compose(QUICK), tmp_path / "b", show_progress=False)
    c = evolve(compose(QUICK + ["seed=5"]), tmp_path / "c", show_progress=False)
    assert (tmp_path / "a/metrics.csv").read_bytes() == (tmp_path / "b/metrics.csv").read_bytes()
    assert (tmp_path / "a/metrics.csv").read_bytes() != (tmp_path / "c/metrics.csv").read_bytes()
    assert all(np.array_equal(x, y) for x, y in zip(a.best_genome, b.best_genome, strict=True))
    assert not np.array_equal(a.best_genome[0], c.best_genome[0])


def _first_genomes(seed, runs):
    from embedrl.evolution.loop import first_population
    genomes, _ = first_population(compose(QUICK).es, 35, seed, runs)
    return list(genomes)


def test_every_seed_and_run_has_a_stream_of_its_own():
    # seed + r made run 1 of seed 0 run 0 of seed 1: a seed sweep counted runs twice
    pairs = {(s, r): g for s in range(3) for r, g in enumerate(_first_genomes(s, 4))}
    keys = list(pairs)
    for i, a in enumerate(keys):
        for b in keys[i + 1:]:
            assert not np.allclose(pairs[a], pairs[b]), (a, b)
    # run r of a seed does not depend on how many runs there are
    for r, g in enumerate(_first_genomes(1, 2)):
        assert np.array_equal(g, pairs[(1, r)])


def test_seed_sweep_shares_no_run(tmp_path):
    evolve(compose(QUICK), tmp_path / "s0", show_progress=False)
    evolve(compose(QUICK + ["seed=1"]), tmp_path / "s1", show_progress=False)
    rows = [[ln.split(",")[3:] for ln in (tmp_path / f"s{s}/metrics.csv").read_text()
             .splitlines()[1:]] for s in (0, 1)]
    assert not any(a == b for a in rows[0] for b in rows[1])


def test_finished_run_is_not_recomputed_and_budget_can_grow(tmp_path):
    evolve(compose(QUICK), tmp_path / "r", show_progress=False)
    before = (tmp_path / "r/metrics.csv").read_bytes()
    t0 = time.perf_counter()
    evolve(compose(QUICK), tmp_path / "r", show_progress=False)
    assert (tmp_path / "r/metrics.csv").read_bytes() == before
    assert time.perf_counter() - t0 < 5
    longer = [o if not o.startswith("max_evals") else "max_evals=70" for o in QUICK]
    evolve(compose(longer), tmp_path / "r", show_progress=False)
    evolve(compose(longer), tmp_path / "fresh", show_progress=False)
    fresh = (tmp_path / "fresh/metrics.csv").read_bytes()
    assert (tmp_path / "r/metrics.csv").read_bytes() == fresh


def test_other_config_in_the_same_folder_is_refused(tmp_path):
    evolve(compose(QUICK), tmp_path / "r", show_progress=False)
    with pytest.raises(UserError, match="holds a run of another config.*seed"):
        evolve(compose(QUICK + ["seed=3"]), tmp_path / "r", show_progress=False)


def test_a_folder_written_before_policy_kind_and_online_resumes(tmp_path):
    """Folders from before issue 10 have no policy.kind and no online: they ran the IBP
    on an embedding fitted once, and resume (round 250 of the grid continues round 100's
    folders, written by commit 3228450)."""
    import yaml
    evolve(compose(QUICK), tmp_path / "r", show_progress=False)
    path = tmp_path / "r/config.yaml"
    old = yaml.safe_load(path.read_text())
    del old["policy"]["kind"]
    del old["online"]
    path.write_text(yaml.safe_dump(old))
    longer = [o if not o.startswith("max_evals") else "max_evals=70" for o in QUICK]
    evolve(compose(longer), tmp_path / "r", show_progress=False)       # no refusal
    path.write_text(yaml.safe_dump(old))
    with pytest.raises(UserError, match="differs in: method, policy"):
        evolve(compose(longer + ["policy=allocation"]), tmp_path / "r", show_progress=False)
    with pytest.raises(UserError, match="differs in: embedding, method, online"):
        evolve(compose(longer + ["embedding=isomap", "online=align"]), tmp_path / "r",
               show_progress=False)


def _longer(budget):
    return [o if not o.startswith("max_evals") else f"max_evals={budget}" for o in QUICK]


def test_fitness_record_holds_every_evaluation_of_metrics(tmp_path):
    evolve(compose(QUICK), tmp_path / "r", show_progress=False)
    record = np.load(tmp_path / "r/fitness.npy")
    assert record.shape == (3, 2, 14) and record.dtype == np.float64
    rows = [ln.split(",") for ln in (tmp_path / "r/metrics.csv").read_text().splitlines()[1:]]
    for row in rows:             # best, mean and worst of each row are the record's
        f = record[int(row[1]) - 1, int(row[0])]
        assert (float(row[3]), float(row[5])) == (f.max(), f.min())
        assert float(row[4]) == f.mean()


@pytest.mark.parametrize("cut", [0, 1])
def test_a_folder_without_checkpoint_replays_its_record_and_continues_bytewise(tmp_path, cut,
                                                                               tally):
    """A committed round keeps metrics.csv, best_genomes.csv, config.yaml and fitness.npy:
    continued from them alone it ends with the bytes of a run never stopped (``cut``: a
    kill after the metrics rows of a generation but before its record)."""
    import shutil
    evolve(compose(QUICK), tmp_path / "r", show_progress=False)
    kept = tmp_path / "kept"
    kept.mkdir()
    for name in ("metrics.csv", "best_genomes.csv", "config.yaml", "fitness.npy"):
        shutil.copy(tmp_path / "r" / name, kept / name)
    if cut:                      # one generation more in metrics.csv than in the record
        record = np.load(kept / "fitness.npy")
        np.save(kept / "fitness.npy", record[:2])
    evolve(compose(_longer(70)), kept, show_progress=False)
    evolve(compose(_longer(70)), tmp_path / "fresh", show_progress=False)
    for name in ("metrics.csv", "best_genomes.csv", "fitness.npy"):
        assert (kept / name).read_bytes() == (tmp_path / "fresh" / name).read_bytes(), name
    with pytest.raises(UserError, match="holds a run of another config.*seed"):
        (kept / "checkpoint.pkl").unlink()
        evolve(compose(_longer(70) + ["seed=3"]), kept, show_progress=False)
    tally["resume: folders without a checkpoint, replayed from fitness.npy and continued"] += 1


def test_a_record_that_does_not_fit_the_config_is_a_clear_error(tmp_path):
    evolve(compose(QUICK), tmp_path / "r", show_progress=False)
    (tmp_path / "r/checkpoint.pkl").unlink()
    record = np.load(tmp_path / "r/fitness.npy")
    np.save(tmp_path / "r/fitness.npy", record[:, :, :5])
    with pytest.raises(UserError, match="records 2 runs of population 5.*2 of 14"):
        evolve(compose(QUICK), tmp_path / "r", show_progress=False)


def test_damaged_checkpoint_is_a_clear_error_and_keeps_metrics(tmp_path):
    evolve(compose(QUICK), tmp_path / "r", show_progress=False)
    metrics = (tmp_path / "r/metrics.csv").read_bytes()
    ck = tmp_path / "r/checkpoint.pkl"
    ck.write_bytes(ck.read_bytes()[:100])
    with pytest.raises(UserError, match="checkpoint .* is damaged"):
        evolve(compose(QUICK), tmp_path / "r", show_progress=False)
    assert (tmp_path / "r/metrics.csv").read_bytes() == metrics


def _generations_written(path):
    if not path.is_file():
        return 0
    return max(0, len(path.read_text().splitlines()) - 1) // 2


KILLED = [sys.executable, "-m", "embedrl", *QUICK, "max_evals=84"]  # 6 generations


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The run never stopped, once for every signal: the command's own ``evolve`` in this
    process (a process of its own would spend most of its time importing)."""
    out = tmp_path_factory.mktemp("uninterrupted")
    evolve(compose([*QUICK, "max_evals=84"]), out, show_progress=False)
    return out


@pytest.mark.parametrize("sig", [signal.SIGINT])   # SIGKILL: test_soak.py, 20 times
def test_kill_and_resume_matches_uninterrupted(tmp_path, sig, uninterrupted, tally):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    out = tmp_path / "killed"
    # Ctrl-C as at a terminal, even where the test runs in the background of a shell
    # without job control (which starts its children with SIGINT ignored)
    proc = subprocess.Popen(KILLED + [f"hydra.run.dir={out}"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 300
    while _generations_written(out / "metrics.csv") < 2 and time.time() < deadline:
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert _generations_written(out / "metrics.csv") < 6, "finished before it was stopped"
    if sig == signal.SIGINT:
        assert proc.returncode == 130 and "run the same command to resume" in err
        assert "Traceback" not in err
    again = subprocess.run(KILLED + [f"hydra.run.dir={out}"], capture_output=True, text=True,
                           timeout=600, env=env)
    assert again.returncode == 0, again.stderr
    assert (out / "metrics.csv").read_bytes() == (uninterrupted / "metrics.csv").read_bytes()
    assert (out / "best_genomes.csv").read_bytes() == \
        (uninterrupted / "best_genomes.csv").read_bytes()
    assert (out / "fitness.npy").read_bytes() == (uninterrupted / "fitness.npy").read_bytes()
    tally["resume: runs stopped by Ctrl-C (SIGINT) mid-generation, resumed to the same bytes"] += 1


def test_a_finished_folder_is_answered_only_while_it_is_the_one_its_note_names(tmp_path):
    """done.json stands for the checkpoint it names: a checkpoint moved on (a continuation
    killed before it wrote its note), rows past the checkpoint or a note cut short send the
    run back to the whole look."""
    from embedrl.evolution.checkpoint import RunFolder
    out = tmp_path / "run"
    evolve(compose(QUICK), out, show_progress=False)
    folder = RunFolder(out)
    done = folder.finished()
    state = folder.load()                 # what the whole look reads
    assert (done.evaluations, done.generation) == (state.evaluations, state.generation) == (42, 3)
    assert done.best_so_far == state.best_so_far
    assert done.provenance == state.provenance

    note = folder.done.read_bytes()
    with open(folder.metrics, "a") as f:    # a continuation's rows, written, not checkpointed
        f.write("0,4,56,0.1,0.1,0.1,0.1,0.3,0\n")
    assert folder.finished() is None
    folder.load()                          # cut back to the checkpoint, as a resume does
    assert folder.finished() == done
    folder.done.write_bytes(note[:len(note) // 2])
    assert folder.finished() is None
    folder.done.write_bytes(note)

    evolve(compose(QUICK + ["max_evals=56"]), out, show_progress=False)
    assert folder.finished().evaluations == 56
    folder.done.write_bytes(note)           # as if killed before the new note was written
    assert folder.finished() is None and folder.load().evaluations == 56
