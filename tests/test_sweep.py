"""``uavgym sweep``: the grid, Ray tasks on a local Ray with 2 CPUs, resume, the table, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("ray")

from agents.controller import controller_factory
from agents.policy import load_policy  # noqa: E402
from agents.sweep import Distribution, build_parser, expand, is_finished, main, shared_cpus, trials_from_args  # noqa: E402
from agents.training import train  # noqa: E402
from baselines import EXPERTS  # noqa: E402
from uavgym.control import resolve  # noqa: E402
from uavgym.evaluation import evaluate  # noqa: E402

SCENARIO = '''import dataclasses
from uavgym.scenarios.quadrotor_attitude import SCENARIOS
SHORT = dataclasses.replace(SCENARIOS["randomized"], name="short", duration=1.0, steady_state_from=0.5)
'''


def tiny(tmp, *extra):
    """The command line of a tiny 2 x 2 sweep (beta x training seeds) under ``tmp``."""
    (tmp / "short.py").write_text(SCENARIO)
    return ["--seeds", "0", "1", "--env", "uavgym/QuadrotorAttitude-v0",
            "--set", "beta=0.1,0.2", "timesteps=64", "n_envs=4", "monitor_every=0", "eval_seeds=2",
            f"eval_scenario={tmp / 'short.py'}:SHORT",
            "--hyperparams", "n_steps=8", "batch_size=16", "n_epochs=1",
            "--out", str(tmp / "out"), "--num-cpus", "2", *extra]


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """The tiny sweep, run once: (directory, argv, exit status)."""
    tmp = tmp_path_factory.mktemp("sweep")
    argv = tiny(tmp)
    return tmp, argv, main(argv)


def test_the_table_is_the_mean_and_interval_over_training_seeds_of_evaluating_the_trials(swept):
    from scipy.special import stdtrit

    tmp, argv, status = swept
    assert status == 0
    out = tmp / "out"
    document = json.loads((out / "sweep.json").read_text())
    assert [g["label"] for g in document["groups"]] == ["residual-ppo on paper (beta=0.1)", "residual-ppo on paper (beta=0.2)"]
    expert = resolve(EXPERTS["uavgym/QuadrotorAttitude-v0"]["paper"])
    for group, beta in zip(document["groups"], ("0.1", "0.2")):
        assert group["seeds"] == [0, 1] and group["failed"] == []
        values, changes = [], []
        for seed in (0, 1):
            run = out / f"beta={beta}_seed={seed}"
            result = evaluate("uavgym/QuadrotorAttitude-v0", {"expert": expert, "run": controller_factory(run)},
                              scenario=f"{tmp / 'short.py'}:SHORT", seeds=[1000, 1001])
            metric = result.headline_metric
            values.append(np.mean(result.values["run"][metric]))
            changes.append(values[-1] / np.mean(result.values["expert"][metric]) - 1)
        assert group["metric"] == "ss_rms_rad"
        half = stdtrit(1, 0.975) * np.std(values, ddof=1) / math.sqrt(2)
        assert group["value"]["mean"] == pytest.approx(np.mean(values), rel=1e-12)
        assert group["value"]["high"] == pytest.approx(np.mean(values) + half, rel=1e-9)
        assert group["change"]["mean"] == pytest.approx(np.mean(changes), rel=1e-9, abs=1e-12)
        rivals = evaluate("uavgym/QuadrotorAttitude-v0", {n: resolve(t) for n, t in EXPERTS["uavgym/QuadrotorAttitude-v0"].items()
                                                          if n != "paper"}, scenario=f"{tmp / 'short.py'}:SHORT", seeds=[1000, 1001])
        best = min(rivals.controllers, key=lambda n: np.mean(rivals.values[n][metric]))
        assert group["rival"] == best and group["rival_value"] == pytest.approx(np.mean(rivals.values[best][metric]), rel=1e-12)
        assert group["change_rival"]["mean"] == pytest.approx(np.mean(values) / group["rival_value"] - 1, rel=1e-9)
    assert "residual-ppo on paper (beta=0.1)" in (out / "sweep.md").read_text()
    assert (out / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len((out / "sweep.csv").read_text().splitlines()) == 5


def test_an_evaluation_of_other_seeds_is_a_failed_row(swept, tmp_path):
    import shutil

    from agents.sweep import report

    tmp, argv, _ = swept
    copy = tmp_path / "out"
    shutil.copytree(tmp / "out", copy)
    evaluation = json.loads((copy / "beta=0.1_seed=1" / "evaluation.json").read_text())
    evaluation["seeds"] = [7, 8]
    (copy / "beta=0.1_seed=1" / "evaluation.json").write_text(json.dumps(evaluation))
    document = report(trials_from_args(build_parser().parse_args(argv)), copy)
    row = next(t for t in document["trials"] if t["run_dir"] == "beta=0.1_seed=1")
    assert row["status"] == "failed" and "not of this trial's configuration" in row["error"]
    assert document["groups"][0]["seeds"] == [0] and document["groups"][1]["seeds"] == [0, 1]


def test_a_trial_gives_the_model_of_the_same_training_run_alone(swept, tmp_path):
    tmp, argv, _ = swept
    trial = next(t for t in trials_from_args(build_parser().parse_args(argv)) if t.name == "beta=0.2_seed=1")
    train(trial.config, tmp_path / "alone", progress_bar=False)
    swept_policy, _ = load_policy(tmp / "out" / trial.name)
    alone, _ = load_policy(tmp_path / "alone")
    a, b = swept_policy.state_dict(), alone.state_dict()
    assert a.keys() == b.keys() and all(np.array_equal(a[k].numpy(), b[k].numpy()) for k in a)


def test_a_rerun_trains_only_the_unfinished_trials(swept, capsys):
    tmp, argv, _ = swept
    out = tmp / "out"
    kept = {name: (out / name / "model.zip").stat().st_mtime_ns for name in ("beta=0.1_seed=0", "beta=0.2_seed=0")}
    (out / "beta=0.1_seed=1" / "model.zip").unlink()  # interrupted after its last checkpoint: resumed
    for path in sorted((out / "beta=0.2_seed=1").rglob("*"), reverse=True):  # never started: trained afresh
        path.unlink() if path.is_file() else path.rmdir()
    capsys.readouterr()
    assert main(argv) == 0
    lines = capsys.readouterr().out
    assert "beta=0.1_seed=0: finished before, skipped" in lines and "beta=0.1_seed=1: resumed" in lines
    assert "beta=0.2_seed=1: done" in lines
    assert {name: (out / name / "model.zip").stat().st_mtime_ns for name in kept} == kept
    assert (out / "beta=0.2_seed=1" / "model.zip").is_file()


def test_a_crashing_trial_is_a_failed_row_and_the_others_finish(tmp_path, capsys):
    (tmp_path / "boom.py").write_text("class Boom:\n    def __init__(self, spec, num_envs=1):\n        raise RuntimeError('boom')\n")
    argv = [a for a in tiny(tmp_path) if a != "beta=0.1,0.2"]
    argv[argv.index("--seeds") + 1: argv.index("--seeds") + 3] = ["0"]
    argv[argv.index("--set") + 1:argv.index("--set") + 1] = [f"expert=paper,{tmp_path / 'boom.py'}:Boom"]
    assert main(argv) == 1
    printed = capsys.readouterr().out
    assert "failed" in printed and "RuntimeError: boom" in printed
    document = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert [t["status"] for t in document["trials"]] == ["done", "failed"]
    assert (tmp_path / "out" / "expert=paper_seed=0" / "model.zip").is_file()


@pytest.mark.parametrize("extra, word", [
    (["--set", "nope=1"], "unknown sweep key 'nope'"),
    (["--set", "beta="], "empty grid"),
    (["--address", "127.0.0.1:1"], "no Ray cluster answers"),
    (["--address", "nowhere"], "--address must be"),
    (["--samples", "0"], "samples must be a positive integer"),
    (["--samples", "2", "--search-seed", "-1"], "search_seed must be an integer >= 0"),
    (["--samples", "2", "--hyperparams", "learning_rate=normal(0,1)"], "unknown distribution 'normal'"),
    (["--samples", "2", "--hyperparams", "learning_rate=uniform(1,1)"], "needs finite low < high"),
    (["--cpus-per-trial", "0"], "--cpus-per-trial must be > 0"),
])
def test_bad_input_is_one_line_and_exit_status_2(extra, word, tmp_path, capsys):
    assert main(["--out", str(tmp_path / "o"), *extra]) == 2
    err = capsys.readouterr().err
    assert word in err and len(err.strip().splitlines()) == 1


def test_a_sweep_without_ray_names_the_extra(tmp_path, capsys, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "ray", None)
    assert main(["--out", str(tmp_path / "o")]) == 2
    assert "pip install 'uavgym[sweep]'" in capsys.readouterr().err


def test_a_sweep_file_is_the_same_grid(tmp_path):
    (tmp_path / "s.yml").write_text("seeds: [0, 1]\nset: {beta: [0.1, 0.2], timesteps: 64}\nhyperparams: {learning_rate: [3e-4, 1e-3]}\n")
    trials = trials_from_args(build_parser().parse_args(["--file", str(tmp_path / "s.yml"), "--out", "x"]))
    assert len(trials) == 8 and trials[0].name == "beta=0.1_learning_rate=0.0003_seed=0"
    assert trials[0].config.hyperparams["learning_rate"] == 3e-4 and trials[0].config.timesteps == 64
    (tmp_path / "bad.yml").write_text("grid: {}\n")
    with pytest.raises(ValueError, match="unknown sweep key 'grid'"):
        trials_from_args(build_parser().parse_args(["--file", str(tmp_path / "bad.yml"), "--out", "x"]))
    with pytest.raises(ValueError, match="empty grid"):
        expand([], {}, {})


def test_a_sweep_killed_midway_resumes_without_rerunning_finished_trials(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    argv = tiny(tmp_path, "--num-cpus", "1", "--cpus-per-trial", "1", "--no-progress")  # one trial at a time
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", "import sys; from agents.sweep import main; sys.exit(main(sys.argv[1:]))", *argv],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.time() + 180
        while not any(is_finished(d) for d in out.glob("*")) and proc.poll() is None and time.time() < deadline:
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and the local Ray it started, as a hard kill would
    finally:
        proc.wait()
    time.sleep(3)  # a Ray worker whose raylet is gone exits within about a second; it may finish the trial it holds
    finished = {d.name: (d / "model.zip").stat().st_mtime_ns for d in out.glob("*") if is_finished(d)}
    assert 1 <= len(finished) < 4
    import contextlib
    import io

    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(argv) == 0
    lines = printed.getvalue()
    assert all(f"{name}: finished before, skipped" in lines for name in finished)
    assert lines.count(": done in") + lines.count(": resumed in") == 4 - len(finished)
    assert {name: (out / name / "model.zip").stat().st_mtime_ns for name in finished} == finished
    assert json.loads((out / "sweep.json").read_text())["groups"][0]["seeds"] == [0, 1]


def test_a_random_search_draws_the_same_trials_for_the_same_search_seed(tmp_path):
    def trials(*extra):
        return trials_from_args(build_parser().parse_args(["--out", "x", "--seeds", "0", "1", "--set", "beta=0.1,0.2,0.3",
                                                           "--hyperparams", "learning_rate=loguniform(1e-4,1e-3)",
                                                           "n_epochs=randint(3,10)", *extra]))

    drawn = trials("--samples", "4")
    assert [t.name for t in drawn] == [t.name for t in trials("--samples", "4")]
    assert [t.name for t in drawn] != [t.name for t in trials("--samples", "4", "--search-seed", "1")]
    assert len(drawn) == 8 and [t.config.seed for t in drawn] == [0, 1] * 4
    for t in drawn:
        rate, epochs = t.config.hyperparams["learning_rate"], t.config.hyperparams["n_epochs"]
        assert 1e-4 <= rate <= 1e-3 and float(f"{rate:.3g}") == rate and f"learning_rate={rate}" in t.name
        assert isinstance(epochs, int) and 3 <= epochs <= 10 and t.config.beta in (0.1, 0.2, 0.3)
    (tmp_path / "s.yml").write_text("samples: 4\nseeds: [0, 1]\nset: {beta: [0.1, 0.2, 0.3]}\n"
                                    "hyperparams: {learning_rate: {loguniform: [1.0e-4, 1.0e-3]}, n_epochs: {randint: [3, 10]}}\n")
    from_file = trials_from_args(build_parser().parse_args(["--out", "x", "--file", str(tmp_path / "s.yml")]))
    assert [t.name for t in from_file] == [t.name for t in drawn]
    with pytest.raises(ValueError, match="a range needs a random search"):
        trials()
    with pytest.raises(ValueError, match="7 samples asked of a grid of 6"):
        trials_from_args(build_parser().parse_args(["--out", "x", "--samples", "7", "--set", "beta=0.1,0.2,0.3",
                                                    "--hyperparams", "n_epochs=5,10"]))
    with pytest.raises(ValueError, match="needs low > 0"):
        Distribution("loguniform", 0.0, 1.0)


def test_trials_share_the_cpus_when_there_are_more_trials_than_cpus():
    assert shared_cpus(2, 3) == 0.66 and 3 * shared_cpus(2, 3) <= 2  # 3 seeds on 2 cores: all at once
    assert shared_cpus(2, 2) == shared_cpus(2, 1) == shared_cpus(16, 3) == 1.0
    assert shared_cpus(2, 100) == 0.25  # at most 4 trials per CPU


def test_a_trial_has_the_configuration_of_the_same_train_command():
    from agents.cli import config_from_args, parse_args

    options = ["--env", "uavgym/SlungLoad-v0", "--pure", "--timesteps", "5000", "--n-envs", "16", "--eval-seeds", "3",
               "--error-scale", "0.01", "--monitor-every", "0"]
    trials = trials_from_args(build_parser().parse_args([*options, "--seeds", "0", "4", "--out", "x",
                                                         "--hyperparams", "learning_rate=1e-3"]))
    for trial, seed in zip(trials, (0, 4)):
        alone = config_from_args(parse_args([*options, "--seed", str(seed), "--hyperparams", "learning_rate=1e-3"]))
        alone.validate()  # as train.py does: the budget and hyperparameters resolved from the file
        assert trial.config == alone and trial.config.hyperparams["learning_rate"] == 1e-3
    with pytest.raises(ValueError, match="given twice"):
        trials_from_args(build_parser().parse_args(["--beta", "0.1", "--set", "beta=0.2", "--out", "x"]))
