"""Generated bad input: malformed arena files and bad overrides of every config group and
top-level key.  Each must give one line naming the value (``error: ...``), exit status 2,
no traceback, and nothing written.  A few hundred run in this process (the loaders and the
command-line check, ``app.main.cli``), a few dozen through the real ``python -m embedrl``;
the counts are printed at the end of the run (conftest.py).  Seeded: the same cases on
every run.
"""

import copy
import math
import os
import random
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest
import yaml
from budget import scaled

from embedrl.paths import conf_dir
from embedrl.sim.arena import Arena, ArenaError

ARENAS = {name: yaml.safe_load((conf_dir() / "arena" / f"{name}.yaml").read_text())
          for name in ("empty", "one_obstacle", "two_obstacles", "collect")}
# 120 overrides: about two rounds of the keys (57), each in process a Hydra compose of 0.4 s
N_ARENAS, N_OVERRIDES = scaled(300), scaled(120)
N_PROCESS_OVERRIDES, N_PROCESS_ARENAS = scaled(5), scaled(1)    # through the real command


def _mutate(rng: random.Random, data: dict) -> tuple[object, str]:
    """A copy of an arena's mapping made invalid in one way; (document, what to expect
    the error to name)."""
    d = copy.deepcopy(data)
    kind = rng.choice(["drop", "type", "nonfinite", "empty", "row", "inverted", "inside",
                       "at_goal", "goal_outside", "not_a_mapping", "yaml"])
    key = rng.choice(["rects", "starts", "goal_x"])
    if kind == "drop":
        del d[key]
        return d, key
    if kind == "type":
        bad = rng.choice(["abc", True, {"a": 1}, None, [1.0, 2.0]] if key == "goal_x"
                         else ["abc", True, 3, None, {"a": 1}])
        d[key] = bad
        return d, key
    if kind == "nonfinite":
        bad = rng.choice([math.nan, math.inf, -math.inf])
        if key == "goal_x":
            d[key] = bad
        else:
            row = rng.randrange(len(d[key]))
            d[key][row][rng.randrange(len(d[key][row]))] = bad
        return d, key
    if kind == "empty":
        key = rng.choice(["rects", "starts"])
        d[key] = []
        return d, key
    if kind == "row":
        key = rng.choice(["rects", "starts"])
        row = rng.randrange(len(d[key]))
        d[key][row] = rng.choice([d[key][row][:-1], d[key][row] + [0.0],
                                  d[key][row][:-1] + ["x"], "row"])
        return d, key
    if kind == "inverted":
        i = rng.randrange(len(d["rects"]))
        x0, y0, x1, y1 = d["rects"][i]
        d["rects"][i] = [x1 + 0.5, y0, x0, y1] if rng.random() < 0.5 else [x0, y1 + 0.5, x1, y0]
        return d, "rects"
    if kind == "inside":
        r = d["rects"][rng.randrange(len(d["rects"]))]
        i = rng.randrange(len(d["starts"]))
        d["starts"][i] = [(r[0] + r[2]) / 2, (r[1] + r[3]) / 2, 0.0]
        return d, "starts"
    if kind == "at_goal":
        i = rng.randrange(len(d["starts"]))
        d["starts"][i][0] = d["goal_x"] - 0.05
        return d, "starts"
    if kind == "goal_outside":
        d["goal_x"] = max(r[2] for r in d["rects"]) + rng.uniform(0.1, 5)
        return d, "goal_x"
    if kind == "not_a_mapping":
        return rng.choice([[1, 2, 3], "just text", 42]), "mapping"
    return "rects: [[0, 0, 1\nstarts: ]", "YAML"


def _one_line(text: str) -> bool:
    return len(text.strip().splitlines()) == 1 and "Traceback" not in text


def test_generated_bad_arena_files_are_one_line_errors(tmp_path, tally):
    rng = random.Random(26)
    for i in range(N_ARENAS):
        doc, names = _mutate(rng, ARENAS[rng.choice(sorted(ARENAS))])
        path = tmp_path / f"bad{i}.yaml"
        path.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc))
        with pytest.raises(ArenaError) as info:
            Arena.load(path)
        msg = str(info.value)
        assert _one_line(msg) and str(path) in msg and names in msg, (i, doc, msg)
        tally["bad input: arena files (in process)"] += 1


def _domains():
    """For every config group and top-level key: values it must refuse, and the overrides
    that put the key in play (a group's option, an embedding that has the parameter)."""
    numbers = ["abc", "nan", "[1,2]", "{a: 1}"]
    positive = ["0", "-1", "-0.5", "inf", *numbers]
    count = ["0", "-3", "2.5", "inf", *numbers]
    d = {
        # top-level keys
        "sensors": (["5", "0", "-6", "7.5", "1e9", "true", *numbers], []),
        "dim": (["0", "-1", "2.5", "73", *numbers], []),
        "runs": (count, []), "max_evals": (count, []), "seed": (["-1", "2.5", *numbers], []),
        "device": (["tpu", "gpu", "42"], []), "objective": (["best", "42"], []),
        "paper_grid": (["maybe", "2", "[1]"], []), "portable": (["maybe", "2", "[1]"], []),
        "+experiment": (["nope", "42"], []),
        # the groups' options
        "arena": (["mars", "nowhere.yaml"], []), "embedding": (["umap2", "42"], []),
        "policy": (["alloc"], []), "es": (["pso"], []), "sim": (["fast"], []),
        "collect": (["lots"], []), "engine": (["turbo"], []), "online": (["maybe"], []),
        "faults": (["broken"], []), "logger": (["printer"], []),
        # the groups' keys
        **{f"sim.{k}": (positive, []) for k in ("radius", "max_range", "dt", "speed_free",
                                                 "speed_sensing")},
        "sim.max_steps": (count, []),
        "es.x0": (["inf", "nan", *numbers[:1]], []), "es.sigma0": (positive, []),
        "es.popsize": (["0", "1", "-3", "2.5", *numbers], []),
        # the optimizers' own keys, each with the optimizer that has it
        "es.center_learning_rate": (positive, ["es=pgpe"]),
        "es.max_speed": (positive, ["es=pgpe"]),
        "es.stdev_learning_rate": (positive, ["es=pgpe"]),
        "es.parenthood_ratio": (["0", "1", "1.5", "-0.2", *numbers], ["es=cem"]),
        "es.budget": (["0", "-1", "2.5", *numbers], ["es=ngopt"]),
        "collect.robots": (count, []), "collect.pool": (count, []),
        "collect.n_d": (["0", "1", "-3", "2.5", *numbers], []),
        "collect.hold_min": (positive, []), "collect.hold_max": (["0.1", *positive], []),
        "collect.seed": (["-1", "2.5", *numbers], []), "collect.arena": (["mars"], []),
        "engine.kind": (["bogus", "1"], []), "engine.cached": (["1", "0", "2.5", *numbers], []),
        "engine.laps": (["sometimes", "1", "true"], []),
        "engine.lap_fire_margin": (["-1", "1.5", "2", "nan", *numbers[:1]], []),
        "online.every": (count, ["online=align"]),
        "online.fresh": (["0", "5000", "2.5", *numbers], ["online=align"]),
        "faults.p": (["-0.1", "1.5", "nan", *numbers], ["faults=dead"]),
        "faults.sigma": (["-1", "nan", "inf", *numbers], ["faults=noise"]),
        "faults.k": (["-1", "2.5", "100", *numbers], ["faults=dead"]),
        "policy.n_instances": (count, []),
        "policy.k": (["0", "73", "2.5", *numbers], ["policy=allocation"]),
        "embedding.n_neighbors": (["0", "-1", "2.5", *numbers], ["embedding=isomap"]),
        "embedding.projection": (["magic", "1"], []),
        "embedding.neighbors": (["nearest", "1"], []),
        "embedding.clip_alpha": (["maybe", "2"], []),
        "embedding.kernel": (["magic"], ["embedding=kpca"]),
        "embedding.gamma": (["-1", "0", "nan", *numbers[:1]], ["embedding=kpca"]),
    }
    return d


# Top-level keys whose every value is valid: names, not settings (``method`` names the
# condition's folder, ``sweep_name`` a sweep's)
FREE = {"method", "sweep_name"}


def _bad_overrides(n: int, seed: int) -> list[tuple[list[str], str, str]]:
    """n random (overrides, key, value): a bad value of a key, in a random valid context
    (arena, sensors, dim) around it.  The keys come in shuffled rounds, each key once a
    round, so that every key is drawn once n reaches the number of keys."""
    rng = random.Random(seed)
    domains = _domains()
    keys: list[str] = []
    out = []
    for _ in range(n):
        if not keys:
            keys = rng.sample(sorted(domains), len(domains))
        key = keys.pop()
        values, context = domains[key]
        value = rng.choice(values)
        around = [f"arena={rng.choice(['empty', 'one_obstacle', 'two_obstacles'])}"]
        if key not in ("sensors", "dim") and not key.startswith("policy"):
            around.append(rng.choice(["sensors=72", "sensors=24 dim=5", "sensors=6"]))
        args = " ".join(around).split() + context + [f"{key}={value}"]
        out.append((args, key.lstrip("+"), value))
    return out


def test_the_generated_overrides_cover_every_group_and_top_level_key():
    """Every config group of the app and every top-level key has bad values, and the
    in-process draws reach each of them (a new group or key fails here until it does)."""
    from hydra import compose, initialize_config_dir
    with initialize_config_dir(str(conf_dir()), version_base=None):
        cfg = compose("config", return_hydra_config=True)
    groups = set(cfg.hydra.runtime.choices) - {k for k in cfg.hydra.runtime.choices
                                                if k.startswith("hydra")}
    top = {k for k in cfg if k != "hydra" and k not in groups} - FREE
    domains = set(_domains())
    assert groups | top | {"+experiment"} <= domains, (groups | top) - domains
    drawn = {key for _, key, _ in _bad_overrides(N_OVERRIDES, 26)}
    assert {k.lstrip("+") for k in domains} <= drawn, domains - drawn


def _check_cli(args, monkeypatch, capsys, tmp_path):
    from embedrl.app.main import cli
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["embedrl"])
    status = cli(list(args))
    err = capsys.readouterr().err
    return status, err


def test_generated_bad_overrides_are_one_line_errors(tmp_path, monkeypatch, capsys, tally):
    for args, key, value in _bad_overrides(N_OVERRIDES, 26):
        status, err = _check_cli(args, monkeypatch, capsys, tmp_path)
        assert status == 2 and _one_line(err) and err.startswith("error: "), (args, err)
        leaf = key.split(".")[-1]
        assert leaf in err or value in err, (args, err)
        assert not (tmp_path / "outputs").exists() and not (tmp_path / "multirun").exists()
        tally["bad input: overrides (in process)"] += 1


# Combinations that scikit-learn (or scipy, or umap-learn) refuses only deep in a fit: the
# readings kept (collect.n_d) against what an embedding's parameters ask for.  Each template
# is (overrides, the most readings its fit refuses), found by fitting each embedding on
# 2, 3, ... readings; each case draws n_d at or below it.
FEW_READINGS = [
    (["embedding=isomap"], 10),                                   # n_neighbors 10
    (["embedding=isomap", "embedding.n_neighbors=4"], 4),
    (["embedding=isomap", "embedding.method=landmark", "embedding.n_neighbors=6"], 6),
    (["embedding=isomap", "sensors=24", "dim=5", "embedding.n_neighbors=2"], 5),   # dim 5
    (["embedding=kpca", "sensors=24", "dim=5"], 4),
    (["embedding=lle"], 12),                                      # n_neighbors 12
    (["embedding=laplacian", "embedding.n_neighbors=2", "sensors=24", "dim=4"], 5),
    (["embedding=pca", "sensors=24", "dim=5"], 4),
    (["embedding=umap"], 2),
]


def test_generated_combinations_of_readings_and_parameters_are_one_line_errors(
        tmp_path, monkeypatch, capsys, tally):
    rng = random.Random(52)
    for _ in range(scaled(12)):
        template, most = rng.choice(FEW_READINGS)
        n_d = rng.randint(2, most)
        args = [*template, f"collect.n_d={n_d}"]
        status, err = _check_cli(args, monkeypatch, capsys, tmp_path)
        assert status == 2 and _one_line(err), (args, err)
        assert err.startswith(f"error: collect.n_d = {n_d}: ") and "needs at least" in err, \
            (args, err)
        assert not (tmp_path / "outputs").exists()
        tally["bad input: readings against an embedding's parameters (in process)"] += 1


def test_bad_input_through_the_real_command(tmp_path, tally):
    """A few dozen of the same kind, as a user types them: a process each (two at once)."""
    rng = random.Random(126)
    cases = _bad_overrides(N_PROCESS_OVERRIDES, 126)
    # as a new user typed it: a 56-line traceback from scikit-learn before it was checked
    cases.append((["embedding=isomap", "collect.n_d=2"], "collect.n_d", "2"))
    for i in range(N_PROCESS_ARENAS):        # and some broken arena files
        doc, _ = _mutate(rng, ARENAS["one_obstacle"])
        path = tmp_path / f"arena{i}.yaml"
        path.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc))
        cases.append(([f"arena={path}"], "arena", str(path)))
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}

    def run(case):
        args, _, _ = case
        return subprocess.run([sys.executable, "-m", "embedrl", *args], capture_output=True,
                              text=True, cwd=tmp_path, timeout=300, env=env)

    with ThreadPoolExecutor(2) as pool:
        results = list(pool.map(run, cases))
    for (args, key, value), r in zip(cases, results, strict=True):
        assert r.returncode == 2 and _one_line(r.stderr), (args, r.returncode, r.stderr)
        assert r.stderr.startswith("error: "), (args, r.stderr)
        assert key.split(".")[-1] in r.stderr or value in r.stderr, (args, r.stderr)
        tally["bad input: python -m embedrl processes (exit 2, one line)"] += 1
    assert not (tmp_path / "outputs").exists() and not (tmp_path / "multirun").exists()


def test_a_user_error_is_one_line_and_any_other_error_keeps_its_traceback(capsys):
    """The commands catch UserError only: a ValueError from numpy, torch or numba (a bug)
    is not dressed as the user's mistake. UserError is a ValueError for Python callers."""
    from embedrl.config import UserError, run_cli
    from embedrl.sim import Physics

    def bad(argv):
        Physics(max_steps=0)                      # a bad value, raised where it is found
    assert run_cli(bad, []) == 2
    err = capsys.readouterr().err
    assert err == "error: sim.max_steps = 0 must be an integer >= 1\n"

    def bug(argv):
        raise ValueError("operands could not be broadcast together")
    with pytest.raises(ValueError, match="broadcast"):
        run_cli(bug, [])
    assert issubclass(UserError, ValueError)
