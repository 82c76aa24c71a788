"""The command lines as a user meets them: ``uavgym list`` / ``--version`` / ``train`` / ``evaluate`` (custom
scenarios and controllers, labels, progress, plots, the "±" header), ``train.py`` as a thin wrapper with its
resume rules, the one-line message for a missing extra, and the packaging (extras, .gitignore)."""

import argparse
import os
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import gymnasium as gym
import pytest

import uavgym
from agents.config import RunConfig
from harness.cli import catalogue
from harness.cli import main as uavgym_main
from harness.controllers import controller_labels, resolve_controllers
from harness.evaluate import main as evaluate_main
from uavgym.evaluation import metric_title
from uavgym.scenarios import quadrotor_attitude, scenario_table

ROOT = Path(__file__).resolve().parents[1]
ENV_ID = "uavgym/QuadrotorAttitude-v0"
PLAIN = sorted(k for k in gym.registry if k.startswith("uavgym/") and "-Residual-" not in k)


def run(code: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, env=env, timeout=300)


def namespace(**change) -> argparse.Namespace:
    """``uavgym evaluate``'s arguments: one seed of the paper's expert, no files, no progress."""
    ns = dict(env=ENV_ID, scenario=None, perturb=None, controllers=["paper"], reference=None, seeds=1,
              seed_start=1000, jobs=1, out=None, plot=None, no_progress=True)
    return argparse.Namespace(**{**ns, **change})


# ---------------------------------------------------------------- list, --version, help


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        uavgym_main(["--version"])
    assert exit_.value.code == 0 and capsys.readouterr().out.strip() == f"uavgym {uavgym.__version__}"


def test_list_names_every_id_its_scenarios_and_controllers():
    from baselines import controller_names

    text = catalogue()
    for env_id in PLAIN:
        block = text.split(env_id + "\n", 1)[1].split("\nuavgym/")[0]
        table, default = scenario_table(env_id)
        assert f"scenarios:   {default} (default)" in block
        assert all(name in block for name in table)
        assert ", ".join(controller_names(env_id)) in block
        assert env_id.replace("-v0", "-Residual-v0") in block
    assert "mass+30" in text.splitlines()[-1]


def test_reproduce_refuses_a_bad_jobs_count_in_one_line(capsys):
    assert uavgym_main(["reproduce", "000", "--jobs", "0"]) == 2
    assert capsys.readouterr().err == "uavgym reproduce: error: --jobs must be >= 1, got 0\n"


def test_train_help_lists_choices_and_defaults(capsys):
    with pytest.raises(SystemExit):
        uavgym_main(["train", "--help"])
    out = capsys.readouterr().out
    assert out.startswith("usage: uavgym train")
    assert "sac" in out and "(default: ppo)" in out and "uavgym/SlungLoad-v0" in out


# ---------------------------------------------------------------- evaluate: custom scenario and controller


CUSTOM = textwrap.dedent("""
    import dataclasses
    from baselines.quadrotor_attitude import FiniteTimeBackstepping
    from uavgym.scenarios.quadrotor_attitude import SCENARIOS

    SHORT = dataclasses.replace(SCENARIOS["paper"], name="my-short", duration=0.3)
    NOT_A_SCENARIO = 3

    class Mine(FiniteTimeBackstepping):
        pass
""")


@pytest.fixture
def custom_file(tmp_path):
    path = tmp_path / "custom.py"
    path.write_text(CUSTOM)
    return path


def test_a_custom_scenario_file_runs_in_the_env_and_on_the_cli(custom_file, capsys):
    env = gym.make(ENV_ID, scenario=f"{custom_file}:SHORT")
    assert env.unwrapped.scenario.name == "my-short"
    assert evaluate_main(namespace(scenario=f"{custom_file}:SHORT", controllers=["paper", f"{custom_file}:Mine"])) == 0
    out = capsys.readouterr().out
    assert "scenario `my-short`" in out and "| Mine |" in out


def test_a_module_attribute_names_a_custom_scenario(monkeypatch):
    module = type(sys)("my_scenarios")
    module.FAST = quadrotor_attitude.SCENARIOS["nominal"]
    monkeypatch.setitem(sys.modules, "my_scenarios", module)
    assert gym.make(ENV_ID, scenario="my_scenarios:FAST").unwrapped.scenario.name == "nominal"


@pytest.mark.parametrize(
    "change, message",
    [
        ({"scenario": "{file}:NOT_A_SCENARIO"}, "is a int, not a AttitudeScenario"),
        ({"scenario": "{file}:MISSING"}, "has no attribute 'MISSING'"),
        ({"scenario": "no_such_module_here:X"}, "cannot import 'no_such_module_here'"),
        ({"scenario": "/nowhere/at/all.py:X"}, "no file '/nowhere/at/all.py'"),
        ({"controllers": ["{file}:Nope"]}, "has no attribute 'Nope'"),
        ({"controllers": ["{file}:NOT_A_SCENARIO"]}, "is not a class or factory"),
        ({"controllers": ["paper", "paper"]}, "controller 'paper' is given twice"),
        ({"env": "uavgym/QuadrotorAttitude-Residual-v0"}, "give the plain env id"),
        ({"controllers": ["{run}"]}, "was trained on uavgym/SlungLoad-v0, not on uavgym/QuadrotorAttitude-v0"),
    ],
)
def test_bad_custom_names_are_one_line_errors(change, message, custom_file, tmp_path, capsys):
    other = tmp_path / "runs" / "slung"
    RunConfig(env_id="uavgym/SlungLoad-v0", timesteps=100, n_envs=2).save(other)
    names = dict(file=custom_file, run=other)
    change = {k: (v.format(**names) if isinstance(v, str) else [x.format(**names) for x in v]) for k, v in change.items()}
    assert evaluate_main(namespace(**change)) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("uavgym evaluate: error: ") and message in err and err.count("\n") == 1


# ---------------------------------------------------------------- evaluate: labels, reference, progress, header


def test_labels_tell_runs_with_the_same_folder_name_apart():
    experts = ["paper", "pid"]
    assert controller_labels(["paper", "runs/a/tiny", "runs/b/tiny"], experts) == ["paper", "a/tiny", "b/tiny"]
    assert controller_labels(["paper", "runs/a/tiny"], experts) == ["paper", "tiny"]
    assert controller_labels(["x/a/run", "y/a/run", "y/b/run"], experts) == ["x/a/run", "y/a/run", "b/run"]
    assert controller_labels(["pid", "runs/pid"], experts) == ["pid", "runs/pid"]  # an expert keeps its name
    assert controller_labels(["m:Mine", "n:Mine", "paper"], experts) == ["m:Mine", "n:Mine", "paper"]
    with pytest.raises(ValueError, match="given twice"):
        controller_labels(["runs/a", "./runs/a/"], experts)


def test_reference_may_be_given_as_on_the_command_line_or_as_its_label(custom_file, capsys):
    target = f"{custom_file}:Mine"
    for reference in (target, "Mine"):
        assert evaluate_main(namespace(controllers=["paper", target], reference=reference)) == 0
        assert "Change against `Mine`" in capsys.readouterr().out


def test_evaluate_prints_progress_and_says_what_the_spread_is(capsys):
    assert evaluate_main(namespace(no_progress=False, seeds=2)) == 0
    out, err = capsys.readouterr()
    assert "mean ± sample standard deviation over the seeds" in out
    assert "100 % of the episode (2000/2000 steps)" in err and " 50 % of the episode" in err
    assert err.count("\n") == 11  # one line per tenth (not a terminal)


def test_metric_titles_are_words_with_units():
    assert metric_title("rmse_x_m") == "RMSE x (m)"
    assert metric_title("ss_rms_roll_rad") == "steady-state RMS roll (rad)"
    assert metric_title("settling_s") == "settling time (s)"
    assert metric_title("overshoot_roll_pct") == "overshoot roll (%)"
    assert metric_title("dist_est_rms_Nm") == "disturbance estimate RMS (N m)"
    assert metric_title("rms_theta_rad") == "RMS θ (rad)"
    assert metric_title("diverged") == "diverged (fraction of seeds)"
    assert metric_title("residual_energy_j") == "residual energy (J)"


def test_plot_is_a_grid_of_panels(tmp_path, capsys):
    import matplotlib.image

    assert evaluate_main(namespace(controllers=["paper", "pid"], seeds=2, plot=str(tmp_path))) == 0
    image = matplotlib.image.imread(tmp_path / "metrics.png")
    height, width = image.shape[:2]
    assert width <= 1600 and height >= 600  # 8 metrics: two rows of four, not one row of eight


# ---------------------------------------------------------------- train: console script, resume rules


@pytest.fixture
def run_dir(tmp_path):
    directory = tmp_path / "runs" / "tiny"
    RunConfig(timesteps=100, n_envs=2).save(directory)
    return directory


@pytest.mark.parametrize("flag", [["--beta", "0.5"], ["--be", "0.5"], ["--beta=0.5"], ["--pure"], ["--algo", "sac"],
                                  ["--hyperparams", "gamma=0.9"], ["--name", "other"], ["--seed", "0"]])
def test_resume_refuses_every_flag_it_cannot_honour_naming_it(flag, run_dir, capsys):
    before = (run_dir / "config.json").read_text()
    assert uavgym_main(["train", "--resume", str(run_dir), *flag]) == 2
    err = capsys.readouterr().err
    name = "--" + flag[0].lstrip("-").split("=")[0]
    name = {"--be": "--beta"}.get(name, name)
    assert err.startswith(f"uavgym train: error: cannot resume: {name} cannot change a resumed run") and err.count("\n") == 1
    assert (run_dir / "config.json").read_text() == before


def test_resume_takes_timesteps_and_then_checks_the_checkpoints(run_dir, capsys):
    import train as train_script

    assert train_script.main(["--resume", str(run_dir), "--timesteps", "500", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("train.py: error: cannot resume: no checkpoint under") and err.count("\n") == 1


@pytest.mark.parametrize("text, message", [
    ("{", "is not valid JSON"),
    ('{"train_scenario": ["x"]}', "train_scenario must be a scenario name"),
    ('{"beta": "x"}', "beta must be a number"),
    ('{"algo": "nope"}', "unknown algorithm"),
])
def test_resume_of_a_malformed_config_names_the_file(text, message, run_dir, capsys):
    (run_dir / "config.json").write_text(text)
    assert uavgym_main(["train", "--resume", str(run_dir)]) == 2
    err = capsys.readouterr().err
    assert str(run_dir / "config.json") in err and message in err and err.count("\n") == 1


def test_python_train_py_still_runs_as_a_script(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "train.py"), "--resume", str(tmp_path / "none")],
                          capture_output=True, text=True, cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                          timeout=300)
    assert proc.returncode == 2 and proc.stderr.startswith("train.py: error: cannot resume: no config.json")


# ---------------------------------------------------------------- missing extras


def test_without_torch_training_and_loading_say_which_extra_to_install(run_dir):
    code = textwrap.dedent(f"""
        import sys
        sys.modules["torch"] = None  # as if torch were not installed
        import gymnasium as gym, uavgym
        from harness.cli import main
        gym.make("uavgym/QuadrotorAttitude-Residual-v0").reset(seed=0)  # the envs need no torch
        print("train", main(["train", "--timesteps", "10"]))
        print("evaluate", main(["evaluate", "--controllers", "paper", {str(run_dir)!r}, "--seeds", "1"]))
        import train
        print("train.py", train.main([]))
    """)
    proc = run(code)
    assert proc.stdout.split() == ["train", "2", "evaluate", "2", "train.py", "2"], proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert [line.split(": error: ")[0] for line in lines] == ["uavgym train", "uavgym evaluate", "train.py"]
    assert all("needs torch, which is not installed: pip install 'uavgym[rl]'" in line for line in lines)


def test_without_matplotlib_plot_says_which_extra_to_install(tmp_path):
    code = textwrap.dedent(f"""
        import sys
        sys.modules["matplotlib"] = None
        from harness.cli import main
        print(main(["evaluate", "--controllers", "paper", "--seeds", "1", "--plot", {str(tmp_path / 'p')!r}]))
    """)
    proc = run(code)
    assert proc.stdout.strip() == "2"
    assert proc.stderr.strip() == ("uavgym evaluate: error: --plot needs matplotlib, which is not installed: "
                                   "pip install 'uavgym[plots]'")
    assert not (tmp_path / "p").exists()


# ---------------------------------------------------------------- packaging


def test_core_dependencies_are_light_and_extras_hold_the_rest():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]

    def names(requirements):
        return {r.split(">")[0].split("=")[0].split("[")[0].strip().lower() for r in requirements}

    assert names(project["dependencies"]) == {"gymnasium", "numpy", "scipy", "numba"}
    extras = project["optional-dependencies"]
    assert names(extras["rl"]) == {"torch", "stable-baselines3", "tensorboard", "tqdm", "rich", "pyyaml"}
    assert names(extras["plots"]) == {"matplotlib"}
    assert names(extras["sweep"]) == {"ray"}
    assert "pytest>=7" in extras["dev"] and "uavgym[rl,plots,sweep]" in extras["dev"]
    assert "torch>=2.6" in extras["rl"]
    assert project["scripts"]["uavgym"] == "harness.cli:main"


def test_outputs_are_ignored_by_git():
    ignored = (ROOT / ".gitignore").read_text().split()
    assert "runs/" in ignored and "plots/" in ignored


def test_resolve_controllers_labels_match_the_command_line(custom_file):
    controllers = resolve_controllers(ENV_ID, ["paper", f"{custom_file}:Mine"])
    assert list(controllers) == ["paper", "Mine"]
