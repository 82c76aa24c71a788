"""The evaluation harness: paired statistics, same seeds for every controller, the written tables, the CLI."""

import argparse
import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import t as student_t

import uavgym  # noqa: F401
from baselines.quadrotor_attitude import CascadedPID, FiniteTimeBackstepping
from harness.controllers import resolve_controllers
from harness.evaluate import main
from uavgym.evaluation import EvaluationResult, evaluate, paired_difference

ENV_ID = "uavgym/QuadrotorAttitude-v0"
ROOT = Path(__file__).resolve().parents[1]
SEEDS = [11, 12, 13]


def subprocess_env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return env


class Blind:
    """The paper's expert with its observer hidden: the same torques, but no ``disturbance_estimate``."""

    def __init__(self, spec, num_envs=1):
        self._inner = FiniteTimeBackstepping(spec, num_envs)

    def reset(self, seed=None, mask=None):
        self._inner.reset(seed=seed, mask=mask)

    def act(self, m):
        return self._inner.act(m)


@pytest.fixture(scope="module")
def result():
    """paper (reference), its blind copy and the PID on ``randomized`` over 3 seeds, episodes kept."""
    controllers = {"paper": FiniteTimeBackstepping, "blind": Blind, "pid": CascadedPID}
    return evaluate(ENV_ID, controllers, scenario="randomized", seeds=SEEDS, keep_trajectories=True)


def synthetic():
    """A hand-made result with known numbers: b - a = [1, 1.5, 1] on m1; m2 missing for a; m3 diverged once."""
    nan = float("nan")
    values = {
        "a": {"m1": np.array([2.0, 2.0, 2.0]), "m2": np.array([nan, nan, nan]), "m3": np.array([0.5, 0.25, 0.75])},
        "b": {"m1": np.array([3.0, 3.5, 3.0]), "m2": np.array([0.1, 0.2, 0.3]), "m3": np.array([0.5, 0.5, 0.5])},
    }
    return EvaluationResult(ENV_ID, "paper", [1000, 1001, 1002], "a", values)


# ---------------------------------------------------------------- paired_difference


def test_paired_difference_known_mean_and_t_interval():
    reference = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    d = np.array([0.5, 0.7, 0.3, 0.6, 0.4])  # mean 0.5, sample std sqrt(0.025)
    out = paired_difference(reference + d, reference)
    t975 = student_t.ppf(0.975, 4)
    assert t975 == pytest.approx(2.7764451051977987, rel=1e-12)
    half = t975 * math.sqrt(0.025) / math.sqrt(5)
    assert out["mean"] == pytest.approx(0.5, rel=1e-12)
    assert out["low"] == pytest.approx(0.5 - half, rel=1e-12)
    assert out["high"] == pytest.approx(0.5 + half, rel=1e-12)
    assert out["relative"] == pytest.approx(0.5 / 3.0, rel=1e-12)
    # another confidence level uses its own quantile
    out90 = paired_difference(reference + d, reference, confidence=0.9)
    half90 = student_t.ppf(0.95, 4) * math.sqrt(0.025) / math.sqrt(5)
    assert out90["high"] - out90["mean"] == pytest.approx(half90, rel=1e-12)
    assert half90 < half


def test_paired_difference_is_paired_not_a_difference_of_two_samples():
    # wildly different seeds, the same +1 (+-0.1) on each: a paired interval is tight around 1
    reference = np.array([1.0, 10.0, 100.0])
    values = reference + np.array([1.0, 1.1, 0.9])
    out = paired_difference(values, reference)
    half = student_t.ppf(0.975, 2) * 0.1 / math.sqrt(3)
    assert out["mean"] == pytest.approx(1.0, rel=1e-12)
    assert (out["low"], out["high"]) == (pytest.approx(1.0 - half, rel=1e-9), pytest.approx(1.0 + half, rel=1e-9))
    assert out["low"] > 0.7  # an unpaired interval would span hundreds


def test_paired_difference_sign_is_values_minus_reference():
    a, b = np.array([1.0, 2.0, 4.0]), np.array([2.0, 2.5, 4.1])
    ab, ba = paired_difference(a, b), paired_difference(b, a)
    assert ab["mean"] < 0 < ba["mean"]
    assert ab["mean"] == pytest.approx(-ba["mean"], rel=1e-12)
    assert ab["low"] == pytest.approx(-ba["high"], rel=1e-12)


def test_paired_difference_one_seed_has_zero_width():
    out = paired_difference(np.array([3.0]), np.array([2.0]))
    assert out == {"mean": 1.0, "low": 1.0, "high": 1.0, "relative": 0.5}


def test_paired_difference_identical_samples_is_exactly_zero():
    x = np.array([0.3, 0.1, 0.7, 0.2])
    assert paired_difference(x, x.copy()) == {"mean": 0.0, "low": 0.0, "high": 0.0, "relative": 0.0}


def test_paired_difference_constant_shift_has_zero_width():
    x = np.array([1.0, 2.0, 3.0])
    out = paired_difference(x + 0.25, x)
    assert out["low"] == pytest.approx(0.25, abs=1e-12) and out["high"] == pytest.approx(0.25, abs=1e-12)


def test_paired_difference_relative_is_nan_for_a_zero_reference():
    out = paired_difference(np.array([1.0, 2.0]), np.array([0.0, 0.0]))
    assert out["mean"] == 1.5 and math.isnan(out["relative"])


def test_paired_difference_non_finite_gives_no_interval():
    out = paired_difference(np.array([1.0, np.inf, 2.0]), np.array([1.0, 1.0, 1.0]))
    assert out["mean"] == np.inf
    assert not np.isfinite(out["low"]) and not np.isfinite(out["high"])
    out = paired_difference(np.array([np.nan, 1.0]), np.array([1.0, 1.0]))
    assert math.isnan(out["mean"]) and math.isnan(out["low"]) and math.isnan(out["high"])


@pytest.mark.parametrize(
    "values, reference",
    [([1.0, 2.0, 3.0], [1.0, 2.0]), ([[1.0, 2.0]], [[1.0, 2.0]]), ([], []), ([1.0], [1.0, 2.0])],
)
def test_paired_difference_refuses_unpaired_input(values, reference):
    with pytest.raises(ValueError, match="equal-length"):
        paired_difference(np.array(values), np.array(reference))


# ---------------------------------------------------------------- synthetic result: tables agree


def test_synthetic_comparison_and_summary():
    r = synthetic()
    assert r.controllers == ["a", "b"] and r.metrics == ["m1", "m2", "m3"]
    mean, std = r.summary("b", "m1")
    assert mean == pytest.approx(9.5 / 3) and std == pytest.approx(np.std([3.0, 3.5, 3.0], ddof=1))
    c = r.comparison("b", "m1")
    half = student_t.ppf(0.975, 2) * np.std([1.0, 1.5, 1.0], ddof=1) / math.sqrt(3)
    assert c["mean"] == pytest.approx(3.5 / 3) and c["high"] == pytest.approx(3.5 / 3 + half)
    assert c["relative"] == pytest.approx(3.5 / 3 / 2.0)


def test_synthetic_write_tables_agree(tmp_path):
    r = synthetic()
    paths = r.write(tmp_path / "out")
    assert sorted(p.name for p in paths) == ["evaluation.csv", "evaluation.json", "evaluation.md"]
    data = json.loads((tmp_path / "out" / "evaluation.json").read_text())
    assert data["env_id"] == ENV_ID and data["seeds"] == [1000, 1001, 1002] and data["reference"] == "a"
    assert list(data["comparison"]) == ["b"]  # the reference against itself is not listed
    assert data["metrics"]["b"]["m1"]["values"] == [3.0, 3.5, 3.0]
    assert data["metrics"]["a"]["m2"]["mean"] is None and data["metrics"]["a"]["m2"]["values"] == [None] * 3
    assert data["comparison"]["b"]["m2"] == {"mean": None, "low": None, "high": None, "relative": None}
    cmp = data["comparison"]["b"]["m1"]
    assert cmp["mean"] == pytest.approx(3.5 / 3, rel=1e-12)
    assert cmp["low"] == pytest.approx(r.comparison("b", "m1")["low"], rel=1e-12)
    rows = list(csv.DictReader((tmp_path / "out" / "evaluation.csv").open()))
    assert len(rows) == 2 * 3 * 3
    assert [(x["controller"], x["metric"], x["seed"], x["value"]) for x in rows[:3]] == [
        ("a", "m1", "1000", "2.0"), ("a", "m1", "1001", "2.0"), ("a", "m1", "1002", "2.0")]
    m2 = [x["value"] for x in rows if x["controller"] == "a" and x["metric"] == "m2"]
    assert m2 == ["nan"] * 3
    md = (tmp_path / "out" / "evaluation.md").read_text()
    assert md == r.to_markdown()
    assert "3 seeds (seeds 1000..1002)" in md
    assert f"| b | {9.5 / 3:.3g} ± {np.std([3.0, 3.5, 3.0], ddof=1):.3g} |" in md
    table2 = md.split("Change against")[1]
    assert "| a |" not in table2 and "| b |" in table2
    assert f"+{3.5 / 3:.3g} [" in table2 and "(+58 %)" in table2


def test_missing_metric_has_no_spread_either():
    data = synthetic().to_dict()
    assert data["metrics"]["a"]["m2"]["std"] is None


# ---------------------------------------------------------------- evaluate() on the env


def test_every_controller_gets_the_same_seeds(result):
    assert result.seeds == SEEDS and result.reference == "paper"
    assert result.controllers == ["paper", "blind", "pid"]
    first_rows = {name: [run["tracking_error"][0] for run in runs] for name, runs in result.trajectories.items()}
    for name in ("blind", "pid"):
        assert len(result.trajectories[name]) == 3
        for i in range(3):
            np.testing.assert_array_equal(first_rows[name][i], first_rows["paper"][i])
            # the disturbance depends on the seed and time only: the same for every controller
            n = min(len(result.trajectories[name][i]["time"]), len(result.trajectories["paper"][i]["time"]))
            np.testing.assert_array_equal(result.trajectories[name][i]["disturbance"][:n],
                                          result.trajectories["paper"][i]["disturbance"][:n])
    # and the seeds differ from one another (randomized initial states)
    assert not np.array_equal(first_rows["paper"][0], first_rows["paper"][1])


def test_identical_controller_has_exactly_zero_paired_change(result):
    for metric in result.metrics:
        if metric == "dist_est_rms_Nm":
            continue
        np.testing.assert_array_equal(result.values["blind"][metric], result.values["paper"][metric], err_msg=metric)
        c = result.comparison("blind", metric)
        assert (c["mean"], c["low"], c["high"]) == (0.0, 0.0, 0.0), metric


def test_paired_change_matches_a_hand_computation(result):
    checked = 0
    for metric in result.metrics:
        pid, paper = result.values["pid"][metric], result.values["paper"][metric]
        if not (np.all(np.isfinite(pid)) and np.all(np.isfinite(paper))):
            continue
        d = pid - paper
        half = student_t.ppf(0.975, 2) * np.std(d, ddof=1) / math.sqrt(3)
        c = result.comparison("pid", metric)
        assert c["mean"] == pytest.approx(np.mean(d), rel=1e-12, abs=1e-15)
        assert c["low"] == pytest.approx(np.mean(d) - half, rel=1e-12, abs=1e-15)
        assert c["high"] == pytest.approx(np.mean(d) + half, rel=1e-12, abs=1e-15)
        checked += 1
    assert checked >= 5
    # the PID really differs from the expert on the headline metric
    assert np.all(result.values["pid"]["ss_rms_rad"] != result.values["paper"]["ss_rms_rad"])


def test_metrics_agree_with_the_kept_episodes(result):
    import gymnasium as gym

    base = gym.make(ENV_ID, scenario="randomized").unwrapped
    for name in result.controllers:
        for i, run in enumerate(result.trajectories[name]):
            for metric, value in base.episode_metrics(run).items():
                assert result.values[name][metric][i] == pytest.approx(value, rel=0, abs=0, nan_ok=True)


def test_controller_without_observer_has_nan_and_json_null(result):
    assert np.all(np.isfinite(result.values["paper"]["dist_est_rms_Nm"]))
    for name in ("blind", "pid"):
        assert np.all(np.isnan(result.values[name]["dist_est_rms_Nm"]))
    data = result.to_dict()
    json.dumps(data, allow_nan=False)  # strictly valid JSON: no NaN/Infinity tokens
    for name in ("blind", "pid"):
        entry = data["metrics"][name]["dist_est_rms_Nm"]
        assert entry["mean"] is None and entry["values"] == [None, None, None]
        assert data["comparison"][name]["dist_est_rms_Nm"]["mean"] is None
    assert isinstance(data["metrics"]["paper"]["dist_est_rms_Nm"]["mean"], float)


def test_write_produces_tables_that_agree(result, tmp_path):
    result.write(tmp_path)
    data = json.loads((tmp_path / "evaluation.json").read_text())
    rows = list(csv.DictReader((tmp_path / "evaluation.csv").open()))
    assert len(rows) == 3 * len(result.metrics) * 3
    assert list(data["comparison"]) == ["blind", "pid"]
    by_key = {}
    for row in rows:
        by_key.setdefault((row["controller"], row["metric"]), []).append((int(row["seed"]), float(row["value"])))
    for (name, metric), pairs in by_key.items():
        assert [s for s, _ in pairs] == SEEDS
        v = np.array([x for _, x in pairs])
        js = data["metrics"][name][metric]
        assert [None if np.isnan(x) else x for x in v] == js["values"]  # CSV repr round-trips exactly
        if np.all(np.isfinite(v)):
            assert js["mean"] == pytest.approx(np.mean(v), rel=1e-12, abs=1e-15)
            assert js["std"] == pytest.approx(np.std(v, ddof=1), rel=1e-12, abs=1e-15)
            if name != "paper":
                ref = np.array([x for _, x in by_key[("paper", metric)]])
                if np.all(np.isfinite(ref)):
                    assert data["comparison"][name][metric]["mean"] == pytest.approx(np.mean(v - ref), abs=1e-15)
    md = (tmp_path / "evaluation.md").read_text()
    mean = data["metrics"]["pid"]["ss_rms_rad"]["mean"]
    pid_row = next(line for line in md.splitlines() if line.startswith("| pid |"))
    assert f"{mean:.3g}" in pid_row
    assert "| paper |" not in md.split("Change against")[1]


def test_evaluate_refuses_bad_arguments():
    with pytest.raises(ValueError, match="reference"):
        evaluate(ENV_ID, {"paper": FiniteTimeBackstepping}, reference="pid")
    with pytest.raises(ValueError, match="no controllers"):
        evaluate(ENV_ID, {})
    with pytest.raises(ValueError, match="seed"):
        evaluate(ENV_ID, {"paper": FiniteTimeBackstepping}, seeds=[])
    for jobs in (0, 1.5, True):
        with pytest.raises(ValueError, match=f"jobs must be a positive integer, got {jobs!r}"):
            evaluate(ENV_ID, {"paper": FiniteTimeBackstepping}, jobs=jobs)


# ---------------------------------------------------------------- worker processes


def test_workers_give_exactly_the_numbers_and_episodes_of_one_process(result):
    """Two workers (paper and blind in one, pid in the other) against the one-process fixture, to the bit;
    the progress is the slowest worker's and reaches the full episode."""
    calls = []
    controllers = {"paper": FiniteTimeBackstepping, "blind": Blind, "pid": CascadedPID}
    split = evaluate(ENV_ID, controllers, scenario="randomized", seeds=SEEDS, keep_trajectories=True, jobs=2,
                     progress=lambda done, total: calls.append((done, total)))
    assert split.controllers == result.controllers and split.metrics == result.metrics
    for c in result.controllers:
        for m in result.metrics:
            assert np.array_equal(split.values[c][m], result.values[c][m], equal_nan=True), (c, m)
        for one, other in zip(result.trajectories[c], split.trajectories[c], strict=True):
            assert one.keys() == other.keys()
            for key, value in one.items():
                assert np.array_equal(np.asarray(value), np.asarray(other[key])), (c, key)
    total = calls[-1][1]
    assert calls[-1] == (total, total) and [d for d, _ in calls] == sorted(d for d, _ in calls)


def test_more_jobs_than_controllers_is_one_worker_each():
    controllers = {"paper": FiniteTimeBackstepping, "pid": CascadedPID}
    one = evaluate(ENV_ID, controllers, scenario="nominal", seeds=[5])
    many = evaluate(ENV_ID, controllers, scenario="nominal", seeds=[5], jobs=8)
    assert all(np.array_equal(one.values[c][m], many.values[c][m], equal_nan=True)
               for c in one.controllers for m in one.metrics)


class Broken:
    """A controller that cannot be built."""

    def __init__(self, spec, num_envs=1):
        raise ArithmeticError("this controller cannot be built")


def test_a_worker_error_is_raised_in_the_caller():
    with pytest.raises(ArithmeticError, match="cannot be built"):
        evaluate(ENV_ID, {"paper": FiniteTimeBackstepping, "broken": Broken}, seeds=[0], jobs=2)


def test_unknown_controller_name_lists_the_available_ones():
    with pytest.raises(ValueError, match="nope") as err:
        resolve_controllers(ENV_ID, ["paper", "nope"])
    for name in ("paper", "literature", "pid"):
        assert name in str(err.value)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"controllers": ["nope"]}, "unknown controller 'nope': not an expert of uavgym/QuadrotorAttitude-v0 (paper, literature, pid)"),
        ({"controllers": ["runs/missing"]}, "run directory 'runs/missing' does not exist"),
        ({"seeds": 0}, "--seeds must be >= 1, got 0"),
        ({"seed_start": -1}, "--seed-start must be >= 0, got -1"),
        ({"jobs": 0}, "--jobs must be >= 1, got 0"),
        ({"env": "nope/Nothing-v0"}, "unknown env id 'nope/Nothing-v0'"),
        ({"scenario": "nope"}, "unknown scenario 'nope' for QuadrotorAttitude; available: nominal, paper, paper-step, randomized"),
        ({"perturb": ["mass+30", "nope"]}, "unknown perturbation 'nope'; valid: mass+30, mass-30, step-disturbance"),
        ({"reference": "pid"}, "--reference 'pid' is not among the controllers ['paper']"),
    ],
)
def test_main_refuses_bad_arguments_in_one_line_with_status_2(change, message, capsys):
    ns = argparse.Namespace(env=ENV_ID, scenario="paper", perturb=None, controllers=["paper"], reference=None,
                            seeds=1, seed_start=1000, jobs=1, out=None, plot=None, no_progress=True)
    assert main(argparse.Namespace(**{**vars(ns), **change})) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith(f"uavgym evaluate: error: {message}") and err.count("\n") == 1


# ---------------------------------------------------------------- CLI


def test_cli_evaluate_writes_tables_and_plots(tmp_path):
    out, plots = tmp_path / "tables", tmp_path / "plots"
    cmd = [sys.executable, "-m", "harness", "evaluate", "--seeds", "2", "--controllers", "paper", "pid",
           "--out", str(out), "--plot", str(plots), "--jobs", "2"]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, env=subprocess_env(), timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "| paper |" in proc.stdout and "| pid |" in proc.stdout and "Change against `paper`" in proc.stdout
    data = json.loads((out / "evaluation.json").read_text())
    assert data["seeds"] == [1000, 1001] and data["reference"] == "paper" and data["scenario"] == "paper"
    assert list(data["metrics"]) == ["paper", "pid"] and list(data["comparison"]) == ["pid"]
    assert (out / "evaluation.md").read_text().startswith(f"**{ENV_ID}**, scenario `paper`, 2 seeds")
    assert len(list(csv.DictReader((out / "evaluation.csv").open()))) == 2 * len(data["metrics"]["paper"]) * 2
    for name in ("metrics.png", "tracking_error.png"):
        assert (plots / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_evaluating_experts_does_not_import_torch():
    code = (
        "import argparse, sys\n"
        "from harness.evaluate import main\n"
        "before = 'torch' in sys.modules\n"
        f"ns = argparse.Namespace(env={ENV_ID!r}, scenario='paper', perturb=None, controllers=['paper', 'pid'],\n"
        "                        reference=None, seeds=1, seed_start=1000, jobs=1, out=None, plot=None,\n"
        "                        no_progress=True)\n"
        "rc = main(ns)\n"
        "heavy = [m for m in ('torch', 'stable_baselines3', 'agents') if m in sys.modules]\n"
        "print('RESULT', before, rc, ','.join(heavy) or 'none')\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                          env=subprocess_env(), timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "RESULT False 0 none"
