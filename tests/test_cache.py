"""The shared cache: reuse, a race between two processes, rebuild after damage."""

import multiprocessing as mp
import pickle
import time

import pytest
import torch

from embedrl.cache import cached, csv_text, key_of, loads
from embedrl.embedding import make_embedding
from embedrl.embedding.collect import collect_readings
from embedrl.embedding.fitted import fit_cached
from embedrl.sim import Physics

SMALL = {"arena": "collect", "robots": 8, "pool": 1500, "n_d": 200, "hold_min": 0.5,
         "hold_max": 2.0, "seed": 3}


def test_reuse_builds_once(tmp_path):
    calls = []

    def build():
        calls.append(1)
        return {"value": 42}

    assert cached("k", {"a": 1}, build, root=tmp_path) == {"value": 42}
    assert cached("k", {"a": 1}, build, root=tmp_path) == {"value": 42}
    assert cached("k", {"a": 2}, build, root=tmp_path) == {"value": 42}
    assert len(calls) == 2


def test_readings_and_fits_come_back_from_disk(tmp_path, monkeypatch):
    monkeypatch.setenv("EMBEDRL_CACHE", str(tmp_path))
    a = collect_readings(SMALL, Physics())
    files = list((tmp_path / "readings").glob("*.pkl"))
    assert len(files) == 1
    b = collect_readings(SMALL, Physics())
    assert torch.equal(a, b)
    emb = fit_cached(make_embedding("kpca", dim=2), a)
    again = fit_cached(make_embedding("kpca", dim=2), a)
    assert again is not emb and torch.equal(again.Y_, emb.Y_)
    other = fit_cached(make_embedding("kpca", dim=3), a)
    assert other.dim == 3
    assert len(list((tmp_path / "embeddings").glob("*.pkl"))) == 2


def _slow_build_worker(root, out_q):
    def build():
        time.sleep(0.5)  # long enough for both to race
        return list(range(100_000))
    value = cached("race", {"x": 1}, build, root=root)
    out_q.put(len(value))


def test_two_processes_racing(tmp_path):
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    procs = [ctx.Process(target=_slow_build_worker, args=(tmp_path, q)) for _ in range(2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
    assert [q.get(timeout=5), q.get(timeout=5)] == [100_000, 100_000]
    files = list((tmp_path / "race").glob("*.pkl"))
    assert len(files) == 1 and loads(files[0].read_bytes()) == list(range(100_000))
    assert not list((tmp_path / "race").glob("*.tmp"))  # no leftovers


@pytest.mark.parametrize("damage", ["truncate", "flip", "garbage"])
def test_damaged_file_is_rebuilt_with_warning(tmp_path, damage):
    cached("d", {"a": 1}, lambda: [1, 2, 3], root=tmp_path)
    path = tmp_path / "d" / f"{key_of({'a': 1})}.pkl"
    data = path.read_bytes()
    if damage == "truncate":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "flip":
        path.write_bytes(data[:-3] + bytes([data[-3] ^ 0xFF]) + data[-2:])
    else:
        path.write_bytes(pickle.dumps("not ours"))
    with pytest.warns(UserWarning, match="damaged.*rebuilding"):
        assert cached("d", {"a": 1}, lambda: [1, 2, 3], root=tmp_path) == [1, 2, 3]
    assert loads(path.read_bytes()) == [1, 2, 3]


def test_csv_text_keeps_the_column_order_and_writes_the_header_only_when_asked():
    rows = [{"a": 1, "b": "x"}, {"b": "y,z", "a": 0.5}]
    assert csv_text(rows, ["b", "a"]) == 'b,a\nx,1\n"y,z",0.5\n'
    assert csv_text(rows[:1], ["a", "b"], header=False) == "1,x\n"
