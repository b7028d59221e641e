"""PPO beside CMA-ES: the robot-steps of an evolution run counted by running it again
(``evaluate.steps``), and the comparison's numbers on hand-worked folders (``report.compare``)."""

import csv
import math

import numpy as np
import pytest
import yaml

from embedrl.config import UserError, compose
from embedrl.evaluate import steps
from embedrl.report import compare

SMALL = ["collect.pool=3000", "collect.n_d=400"]


def _evolved(tmp_path):
    from embedrl.evolution import evolve
    folder = tmp_path / "sweep/one_obstacle/IBP.6/seed0"
    evolve(compose(["arena=one_obstacle", "embedding=identity", "sensors=6", "runs=2",
                    "max_evals=28", "sim.max_steps=400", *SMALL]),
           folder, show_progress=False)
    return folder


def _rows(path):
    return [{k: int(v) for k, v in r.items()} for r in csv.DictReader(open(path))]


def test_counted_steps_are_the_runs_whatever_the_batch(tmp_path):
    folder = _evolved(tmp_path)
    steps.main([str(tmp_path / "sweep"), "runs=2"])
    rows = _rows(folder / "robot_steps.csv")
    popsize = 14                         # 4 + floor(3 ln 35): IBP.6's 5 x (6 + 1) numbers
    assert [(r["run"], r["generation"], r["evaluations"]) for r in rows] == [
        (0, 1, 14), (1, 1, 14), (0, 2, 28), (1, 2, 28)]
    for run in (0, 1):
        first, second = (r["robot_steps"] for r in rows if r["run"] == run)
        # every episode takes at least one step and at most the time-out
        assert popsize * 5 <= first <= popsize * 5 * 400
        assert popsize * 5 <= second - first <= popsize * 5 * 400
    # one run alone counts what it counted in the batch of two
    alone = steps.count_job(folder, runs=1, max_evals=28, show=False)
    assert alone == [r for r in rows if r["run"] == 0]


def test_a_record_that_is_not_the_run_is_refused(tmp_path):
    folder = _evolved(tmp_path)
    record = np.load(folder / "fitness.npy")
    record[1, 0, 3] += 1e-9
    np.save(folder / "fitness.npy", record)
    with pytest.raises(UserError, match="generation 2 run again differs from fitness.npy"):
        steps.count_job(folder, runs=2, max_evals=28, show=False)
    steps.count_job(folder, runs=2, max_evals=14, show=False)     # generation 1 still holds


@pytest.mark.parametrize("args, message", [
    (["runs=0"], "runs = '0': expected an integer >= 1"),
    (["max_evals=x"], "max_evals = 'x': expected an integer >= 1"),
    (["seeds=3"], "seeds=3: expected key=value with key one of"),
    ([], None),
])
def test_steps_refuses_bad_values(tmp_path, args, message):
    if message is None:                       # no folder: the usage line
        with pytest.raises(UserError, match="usage: python -m embedrl.evaluate.steps"):
            steps.parse(["runs=2"])
        return
    with pytest.raises(UserError, match=message):
        steps.parse([str(tmp_path), *args])


def test_the_step_function_and_first_full_success_by_hand():
    x, y = np.array([10.0, 20, 30]), np.array([0.1, 0.2, 0.5])
    got = compare.value_at(x, y, np.array([5, 10, 15, 30, 40]))
    assert np.isnan(got[0]) and list(got[1:]) == [0.1, 0.1, 0.5, 0.5]
    assert compare.first_full(np.array([5, 10, 15, 20]), np.array([0, 3, 5, 5])) == 15
    assert compare.first_full(np.array([5, 10]), np.array([4, 4])) == math.inf
    assert list(compare.common_grid([np.array([0, 50]), np.array([10, 40, 90])], 5)) == [
        10, 20, 30, 40, 50]


def _job(root, arena, method, header, rows):
    folder = root / arena / method / "seed0"
    folder.mkdir(parents=True)
    config = {"method": method, "arena": {"name": arena}, "runs": 2, "max_evals": 0}
    (folder / "config.yaml").write_text(yaml.safe_dump(config))
    with open(folder / "metrics.csv", "w") as f:
        f.write(",".join(header) + "\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))
    return folder


ES = ["run", "generation", "evaluations", "best", "mean", "worst", "best_so_far", "sigma",
      "successes"]


def test_compare_on_hand_worked_folders(tmp_path):
    # CMA-ES: popsize 10 (50 episodes a generation); runs 0 and 1
    es = _job(tmp_path / "es", "one_obstacle", "IBP.6", ES, [
        (0, 1, 10, 0.1, 0, 0, 0.1, 0.3, 1), (1, 1, 10, 0.2, 0, 0, 0.2, 0.3, 2),
        (0, 2, 20, 0.5, 0, 0, 0.5, 0.3, 5), (1, 2, 20, 0.3, 0, 0, 0.3, 0.3, 3)])
    (es / "robot_steps.csv").write_text("run,generation,evaluations,robot_steps\n"
                                        "0,1,10,1000\n1,1,10,3000\n0,2,20,3000\n1,2,20,5000\n")
    # PPO: run 0 measured at 30 and 80 episodes, run 1 at 40 and 60 (evaluations = / 5)
    _job(tmp_path / "rl", "one_obstacle", "PPO.IBP.6", [*ES, "robot_steps"], [
        (0, 10, 6, 0.4, 0.4, 0.4, 0.4, 1, 5, 1500), (0, 20, 16, 0.1, 0.1, 0.1, 0.4, 1, 1, 3000),
        (1, 10, 8, 0.0, 0.0, 0.0, 0.0, 1, 0, 1500), (1, 20, 12, 0.2, 0.2, 0.2, 0.2, 1, 2, 3000)])
    compare.main([str(tmp_path / "rl"), str(tmp_path / "es"), "--out", str(tmp_path / "out")])
    rows = {r["axis"]: r for r in csv.DictReader(open(tmp_path / "out/compare.csv"))}
    # episodes: PPO's budget is its smaller last spend, 60; CMA-ES at 60 is in generation 1
    e = rows["episodes"]
    assert float(e["budget"]) == 60
    assert float(e["cmaes_mean"]) == pytest.approx(0.15) and e["cmaes_full"] == "0/2"
    assert float(e["ppo_mean"]) == pytest.approx(0.3) and e["ppo_full"] == "1/2"
    assert float(e["ppo_to_full_median"]) == math.inf          # one of two got there
    # robot-steps: budget 3000; CMA-ES run 0 at 3000 (0.5, all goals), run 1 at 3000 (0.2)
    s = rows["robot_steps"]
    assert float(s["budget"]) == 3000
    assert float(s["cmaes_mean"]) == pytest.approx(0.35) and s["cmaes_full"] == "1/2"
    assert float(s["ppo_mean"]) == pytest.approx(0.3)
    assert (tmp_path / "out/compare_one_obstacle.png").stat().st_size > 10_000
    # the table as read: a bootstrap of two runs resamples the lower run twice, both, or
    # the upper twice (1/4, 1/2, 1/4), so its 95 % percentile interval is the two runs
    md = (tmp_path / "out/compare.md").read_text()
    assert ("| one_obstacle | IBP.6 | 60 episodes | 0.150 (0.100 to 0.200) | 0/2, median inf | "
            "0.300 (0.200 to 0.400) | 1/2, median inf |") in md
    with pytest.raises(UserError, match=r"--against input=IBP\.72: PPO ran none; its inputs "
                                        r"here are IBP\.6 \(or raw"):
        compare.main([str(tmp_path / "rl"), str(tmp_path / "es"), "--against", "input=IBP.72"])


def test_the_reduction_difference_by_hand():
    def runs(method, finals):
        return compare.Runs("PPO", "a", method, {"episodes": [np.array([1.0])] * len(finals)},
                            {"episodes": [np.array([f]) for f in finals]},
                            {"episodes": [np.array([0])] * len(finals)})
    pairs = [(None, runs("IBP.72", [0.1, 0.2, 0.3])), (None, runs("Isomap.72.2", [0.4, 0.5, 0.6])),
             (None, runs("IBP.6", [0.3, 0.31, 0.29]))]
    rows = {r["method"]: r for r in compare.reduction_rows(pairs)}
    assert set(rows) == {"PPO.Isomap.72.2", "PPO.IBP.6"}
    iso = rows["PPO.Isomap.72.2"]
    assert iso["minus"] == "PPO.IBP.72" and iso["gap"] == pytest.approx(0.3)
    # equal spreads 0.1, n 3 each: Welch's df is 4, half width t(0.975, 4) * sqrt(2 * 0.01 / 3)
    half = 2.7764451051977987 * math.sqrt(2 * 0.01 / 3)
    assert (iso["welch_low"], iso["welch_high"]) == pytest.approx((0.3 - half, 0.3 + half))
    # told another reference, each input is contrasted with that one
    told = {r["method"]: r for r in compare.reduction_rows(pairs, "IBP.6")}
    assert set(told) == {"PPO.Isomap.72.2", "PPO.IBP.72"}
    assert told["PPO.IBP.72"]["minus"] == "PPO.IBP.6"
    assert told["PPO.IBP.72"]["gap"] == pytest.approx(0.2 - 0.3)


def test_libraries_on_hand_worked_folders(tmp_path):
    """SB3's PPO, torchrl's PPO and CMA-ES (report.libraries): at equal frames the two PPOs'
    rows at SB3's last spend; at equal episodes all three at the fewest any PPO run spent."""
    from embedrl.report import libraries
    _job(tmp_path / "es", "one_obstacle", "IBP.6", ES, [
        (0, 1, 10, 0.1, 0, 0, 0.1, 0.3, 1), (1, 1, 10, 0.2, 0, 0, 0.2, 0.3, 2),
        (0, 2, 20, 0.5, 0, 0, 0.5, 0.3, 5), (1, 2, 20, 0.3, 0, 0, 0.3, 0.3, 3)])
    # torchrl's PPO: run 0 at 30 and 80 episodes, run 1 at 40 and 60; 1500 and 3000 frames
    _job(tmp_path / "rl", "one_obstacle", "PPO.IBP.6", [*ES, "robot_steps"], [
        (0, 10, 6, 0.4, 0.4, 0.4, 0.4, 1, 5, 1500), (0, 20, 16, 0.1, 0.1, 0.1, 0.4, 1, 1, 3000),
        (1, 10, 8, 0.0, 0.0, 0.0, 0.0, 1, 0, 1500), (1, 20, 12, 0.2, 0.2, 0.2, 0.2, 1, 2, 3000)])
    # SB3's: run 0 at 20 and 70 episodes, run 1 at 50 and 90
    _job(tmp_path / "rl", "one_obstacle", "SB3PPO.IBP.6", [*ES, "robot_steps"], [
        (0, 10, 4, 0.3, 0.3, 0.3, 0.3, 1, 3, 1500), (0, 20, 14, 0.5, 0.5, 0.5, 0.5, 1, 5, 3000),
        (1, 10, 10, 0.1, 0.1, 0.1, 0.1, 1, 1, 1500), (1, 20, 18, 0.0, 0.0, 0.0, 0.1, 1, 0, 3000)])
    libraries.main([str(tmp_path / "rl"), str(tmp_path / "es"), "--out", str(tmp_path / "o")])
    table = csv.DictReader(open(tmp_path / "o/libraries.csv"))
    rows = {(r["learner"], r["axis"]): r for r in table}
    assert set(rows) == {("SB3 PPO", "robot_steps"), ("PPO", "robot_steps"),
                         ("SB3 PPO", "episodes"), ("PPO", "episodes"), ("CMA-ES", "episodes")}
    frames = rows[("SB3 PPO", "robot_steps")]
    assert float(frames["budget"]) == 3000 and float(frames["mean"]) == pytest.approx(0.3)
    assert frames["full"] == "1/2" and float(rows[("PPO", "robot_steps")]["mean"]) == \
        pytest.approx(0.3)
    # episodes: the fewest last spend of any PPO run is torchrl's run 1, 60
    assert {float(r["budget"]) for (_, axis), r in rows.items() if axis == "episodes"} == {60}
    assert float(rows[("SB3 PPO", "episodes")]["mean"]) == pytest.approx((0.3 + 0.1) / 2)
    assert float(rows[("PPO", "episodes")]["mean"]) == pytest.approx((0.4 + 0.2) / 2)
    assert float(rows[("CMA-ES", "episodes")]["mean"]) == pytest.approx((0.1 + 0.2) / 2)
    # Wilson's interval of 1 of 2 (z = 1.96): centre 0.5, half width 0.4190...
    assert float(frames["full_low"]) == pytest.approx(0.0945, abs=1e-4)
    contrasts = list(csv.DictReader(open(tmp_path / "o/libraries_contrasts.csv")))
    assert [(c["learner"], c["against"], c["axis"]) for c in contrasts] == [
        ("SB3 PPO", "PPO", "robot_steps"), ("SB3 PPO", "CMA-ES", "episodes"),
        ("PPO", "CMA-ES", "episodes")]
    # P(PPO's run > CMA-ES's) at 60 episodes: 0.4 and 0.2 against 0.1 and 0.2: (1 + 1 + 1
    # + 0.5) / 4; Holm over three rows never lowers a p-value
    assert float(contrasts[2]["prob_improvement"]) == pytest.approx(0.875)
    assert all(float(c["p_holm"]) >= float(c["p_rank"]) for c in contrasts)
    assert (tmp_path / "o/libraries_one_obstacle.png").stat().st_size > 10_000
    # told one contrast, the study makes that one only: Holm over its two rows
    libraries.main([str(tmp_path / "rl"), str(tmp_path / "es"), "--out", str(tmp_path / "c"),
                    "--against", "learner=CMA-ES"])
    told = list(csv.DictReader(open(tmp_path / "c/libraries_contrasts.csv")))
    assert [(c["learner"], c["against"]) for c in told] == [("SB3 PPO", "CMA-ES"),
                                                            ("PPO", "CMA-ES")]
    assert [c["p_rank"] for c in told] == [c["p_rank"] for c in contrasts[1:]]
