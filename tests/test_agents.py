"""The agents package and train.py: config validation, a tiny SAC run end to end, checkpoints, resume,
Ctrl-C, loading a model back as a controller, and refusing mismatched spaces."""

import dataclasses
import json
import shutil

import gymnasium as gym
import numpy as np
import pytest

import agents
import agents.training
import train as train_script
from agents.algorithms import SAC
from agents.config import RunConfig
from agents.config import make_env
from agents.controller import TrainedController
from agents.policy import load_model
from agents.training import latest_checkpoint, train
from baselines.quadrotor_attitude import FiniteTimeBackstepping

ENV_ID = "uavgym/QuadrotorAttitude-v0"
TAU_BAR = 0.8
# a few hundred steps must train: start learning early, small batches, a small buffer (small pickles)
SMALL_SAC = dict(learning_starts=100, batch_size=64, buffer_size=2_000)


def sac(**kwargs) -> RunConfig:
    """A one-copy residual SAC run with the small hyperparameters, on the paper scenario, unmonitored."""
    kwargs.setdefault("hyperparams", dict(SMALL_SAC))
    kwargs.setdefault("train_scenario", "paper")
    return RunConfig(algo="sac", n_envs=1, monitor_every=0, **kwargs)


@pytest.fixture(scope="module", autouse=True)
def one_torch_thread():
    """Tiny networks on 2 shared cores: torch's thread pool only adds contention (10x slower here)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="module")
def trained(tmp_path_factory, one_torch_thread):
    """One residual SAC run of 300 steps with checkpoints every 150: (run_dir, config)."""
    run_dir = tmp_path_factory.mktemp("runs") / "sac-residual"
    config = sac(timesteps=300, checkpoint_every=150, seed=0)
    path = train(config, run_dir, progress_bar=False)
    assert path == run_dir / "model.zip"
    return run_dir, config


def plain_env(scenario="paper"):
    return gym.make(ENV_ID, scenario=scenario)


# ---------------------------------------------------------------- RunConfig


def test_default_config_is_valid():
    RunConfig().validate()
    RunConfig(algo="td3").validate()
    RunConfig(algo="ppo", residual=False, train_scenario="randomized", eval_scenario="nominal").validate()
    # pure RL has no expert, so the expert name is not checked
    RunConfig(residual=False, expert="nope").validate()


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("env_id", "nope/Nothing-v0", "env id"),
        ("env_id", "uavgym/QuadrotorAttitude-Residual-v0", "plain env id"),
        ("algo", "foo", "algorithm"),
        ("algo", "SAC", "algorithm"),
        ("expert", "nope", "expert"),
        ("beta", 0.0, "beta"),
        ("beta", -0.2, "beta"),
        ("beta", 1.5, "beta"),
        ("beta", float("nan"), "beta"),
        ("timesteps", 0, "timesteps"),
        ("timesteps", -5, "timesteps"),
        ("timesteps", 100.5, "timesteps"),
        ("timesteps", "1000", "timesteps"),
        ("action_repeat", 0, "action_repeat"),
        ("n_envs", 0, "n_envs"),
        ("eval_seeds", 0, "eval_seeds"),
        ("checkpoint_every", 0, "checkpoint_every"),
        ("error_scale", 0.0, "error_scale"),
        ("train_scenario", "nope", "train_scenario"),
        ("eval_scenario", "nope", "eval_scenario"),
    ],
)
def test_validate_names_the_bad_field(field, value, match):
    config = dataclasses.replace(RunConfig(), **{field: value})
    with pytest.raises(ValueError, match=match) as err:
        config.validate()
    assert repr(value) in str(err.value) or str(value) in str(err.value)


def test_validate_lists_the_choices():
    with pytest.raises(ValueError) as err:
        RunConfig(algo="foo").validate()
    assert all(name in str(err.value) for name in ("sac", "td3", "ppo"))
    with pytest.raises(ValueError) as err:
        RunConfig(expert="nope").validate()
    assert all(name in str(err.value) for name in ("paper", "literature", "pid"))
    with pytest.raises(ValueError) as err:
        RunConfig(train_scenario="nope").validate()
    assert all(name in str(err.value) for name in ("paper", "randomized", "nominal"))


def test_config_save_load_round_trip(tmp_path):
    config = RunConfig(algo="td3", residual=False, beta=0.35, action_repeat=2, timesteps=1234, seed=7,
                       train_scenario="randomized", error_scale=0.1)
    config.validate()  # fills in the budget and the hyperparameters of the file, as loading does
    assert config.n_envs == 64 and config.hyperparams["policy_kwargs"] == {"net_arch": [64, 64]}
    path = config.save(tmp_path / "run")
    assert path == tmp_path / "run" / "config.json"
    data = json.loads(path.read_text())
    assert data["algo"] == "td3" and data["residual"] is False and data["beta"] == 0.35
    assert RunConfig.load(tmp_path / "run") == config


def test_config_load_refuses_unknown_fields_and_missing_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="config.json"):
        RunConfig.load(tmp_path)
    (tmp_path / "config.json").write_text(json.dumps({"algo": "sac", "learning_rate": 1.0}))
    with pytest.raises(ValueError, match="learning_rate"):
        RunConfig.load(tmp_path)


# ---------------------------------------------------------------- a short run end to end


def test_training_run_writes_model_config_checkpoints_and_tensorboard(trained):
    run_dir, config = trained
    assert (run_dir / "model.zip").is_file()
    assert RunConfig.load(run_dir) == config
    ckpt = run_dir / "checkpoints"
    for steps in (150, 300):
        assert (ckpt / f"model_{steps}_steps.zip").is_file()
    # only the latest replay buffer is kept
    assert sorted(p.name for p in ckpt.glob("*replay_buffer*")) == ["model_replay_buffer_300_steps.pkl"]
    assert latest_checkpoint(run_dir) == (ckpt / "model_300_steps.zip", 300)
    events = list((run_dir / "tb").rglob("events.out.tfevents.*"))
    assert events and events[0].stat().st_size > 0
    model, loaded = load_model(run_dir)
    assert isinstance(model, SAC) and loaded == config
    assert model.num_timesteps == 300
    assert model.observation_space.shape == (24,) and model.action_space.shape == (3,)
    # the small hyperparameters of the test were used (and saved with the model)
    assert model.learning_starts == 100 and model.batch_size == 64


def test_loaded_controller_acts_like_the_model_in_the_training_env(trained):
    run_dir, config = trained
    model, _ = load_model(run_dir)
    env = make_env(config, scenario="randomized")  # the residual wrapper the model trained in
    plain = plain_env("randomized")
    spec = plain.unwrapped.control_spec
    controller = agents.load(run_dir, spec)  # the numpy actor of model.zip
    exact = TrainedController(model, config, spec)  # the same controller on SB3's predict
    assert isinstance(controller, TrainedController)
    obs, _ = env.reset(seed=3)
    plain.reset(seed=3)
    controller.reset(seed=3)
    exact.reset(seed=3)
    biggest = 0.0
    for _ in range(150):
        a, _ = model.predict(obs, deterministic=True)
        biggest = max(biggest, float(np.max(np.abs(a))))
        u = exact.act(plain.unwrapped.measurement)[0]
        obs, _, terminated, truncated, info = env.step(a)
        # the controller's torque is the expert's plus the model's deterministic correction, exactly
        np.testing.assert_array_equal(u, info["expert_input"] + info["residual_input"])
        np.testing.assert_array_equal(u, info["expert_input"] + config.beta * np.asarray(a, float) * TAU_BAR)
        # and the numpy actor's, to the float32 rounding of SB3's network
        np.testing.assert_allclose(controller.act(plain.unwrapped.measurement)[0], u, rtol=0,
                                   atol=1e-6 * config.beta * np.max(TAU_BAR))
        _, _, _, _, plain_info = plain.step(np.clip(spec.normalize(u), -1, 1).astype(np.float32))
        np.testing.assert_array_equal(plain_info["attitude"], info["attitude"])
        assert not (terminated or truncated)
    assert biggest > 1e-3  # the policy does correct the expert, so the comparison above is not vacuous
    # the expert's observer read-out is forwarded, so observer metrics work for residual policies
    np.testing.assert_array_equal(controller.disturbance_estimate, controller.expert.disturbance_estimate)


def test_loading_twice_gives_identical_actions(trained):
    run_dir, _ = trained
    env = plain_env("randomized")
    spec = env.unwrapped.control_spec
    first, second = agents.load(run_dir, spec), agents.load(run_dir, spec)
    first.reset(seed=1)
    second.reset(seed=1)
    env.reset(seed=1)
    for _ in range(100):
        m = env.unwrapped.measurement
        u1, u2 = first.act(m), second.act(m)
        assert u1.shape == (1, 3)
        np.testing.assert_array_equal(u1, u2)
        env.step(np.clip(spec.normalize(u1[0]), -1, 1).astype(np.float32))


def test_two_runs_with_the_same_folder_name_are_two_rows(trained, tmp_path):
    from harness.controllers import resolve_controllers
    from uavgym.evaluation import evaluate

    run_dir, _ = trained
    for parent in ("a", "b"):
        shutil.copytree(run_dir, tmp_path / parent / "tiny")
    controllers = resolve_controllers(ENV_ID, ["paper", str(tmp_path / "a" / "tiny"), str(tmp_path / "b" / "tiny")])
    assert list(controllers) == ["paper", "a/tiny", "b/tiny"]
    result = evaluate(ENV_ID, controllers, scenario="paper", seeds=[1000])
    assert result.controllers == ["paper", "a/tiny", "b/tiny"]
    assert "| a/tiny |" in result.to_markdown() and "| b/tiny |" in result.to_markdown()


def test_trained_model_is_evaluated_like_an_expert(trained):
    from harness.controllers import resolve_controllers
    from uavgym.evaluation import evaluate

    run_dir, _ = trained
    controllers = resolve_controllers(ENV_ID, ["paper", str(run_dir)])
    assert list(controllers) == ["paper", run_dir.name]
    result = evaluate(ENV_ID, controllers, scenario="paper", seeds=[1000])
    values, expert = result.values[run_dir.name], result.values["paper"]
    # a 20 % correction of the paper's expert keeps it flying, and the policy does change the episode
    assert values["diverged"][0] == 0.0
    assert values["ss_rms_rad"][0] != expert["ss_rms_rad"][0]
    # the expert's observer, read through the policy, gives the observer metric
    assert np.isfinite(values["dist_est_rms_Nm"][0])
    assert run_dir.name in result.to_dict()["comparison"]


def test_mismatched_observation_size_is_refused(trained):
    run_dir, _ = trained
    spec = plain_env().unwrapped.control_spec
    with pytest.raises(ValueError, match="do not match") as err:
        agents.load(run_dir, dataclasses.replace(spec, observation_size=spec.observation_size + 1))
    assert "(24,)" in str(err.value) and "(25,)" in str(err.value)


def test_mismatched_action_count_is_refused(trained):
    run_dir, _ = trained
    spec = plain_env().unwrapped.control_spec
    two = dataclasses.replace(spec, input_low=spec.input_low[:2], input_high=spec.input_high[:2],
                              input_names=spec.input_names[:2])
    with pytest.raises(ValueError, match="do not match") as err:
        agents.load(run_dir, two)
    assert "action (2,)" in str(err.value)


def test_spec_without_observe_is_refused(trained):
    run_dir, _ = trained
    spec = plain_env().unwrapped.control_spec
    with pytest.raises(ValueError, match="observe"):
        agents.load(run_dir, dataclasses.replace(spec, observe=None))


def test_loading_a_directory_without_a_run_raises(tmp_path):
    with pytest.raises(FileNotFoundError, match="config.json"):
        agents.load(tmp_path, plain_env().unwrapped.control_spec)
    RunConfig().save(tmp_path)
    with pytest.raises(FileNotFoundError, match="model.zip"):
        agents.load(tmp_path, plain_env().unwrapped.control_spec)


def test_resume_continues_from_the_last_checkpoint(trained, tmp_path):
    source, _ = trained
    run_dir = tmp_path / "resumed"
    shutil.copytree(source, run_dir)
    config = RunConfig.load(run_dir)
    config.timesteps = 450
    train(config, run_dir, resume=True, progress_bar=False)
    model, saved = load_model(run_dir)
    assert model.num_timesteps == 450  # 300 from the checkpoint + 150 more (from scratch it would be 150)
    assert saved.timesteps == 450
    assert latest_checkpoint(run_dir) == (run_dir / "checkpoints" / "model_450_steps.zip", 450)
    # the replay buffer came along: the newest checkpoint's buffer holds the old transitions too
    ckpt = SAC.load(run_dir / "checkpoints" / "model_450_steps.zip", device="cpu")
    ckpt.load_replay_buffer(run_dir / "checkpoints" / "model_replay_buffer_450_steps.pkl")
    assert ckpt.replay_buffer.size() > 400


def test_resume_without_a_checkpoint_raises(tmp_path):
    config = sac(timesteps=300)
    config.save(tmp_path)
    with pytest.raises(FileNotFoundError, match="checkpoint"):
        train(config, tmp_path, resume=True, progress_bar=False)


# ---------------------------------------------------------------- pure RL


def test_pure_rl_trains_and_loads(tmp_path):
    run_dir = tmp_path / "pure"
    config = sac(residual=False, timesteps=200, checkpoint_every=200, seed=1)
    train(config, run_dir, progress_bar=False)
    model, loaded = load_model(run_dir)
    assert loaded.residual is False
    assert model.observation_space.shape == (21,) and model.num_timesteps == 200
    env = plain_env("randomized")
    spec = env.unwrapped.control_spec
    controller = agents.load(run_dir, spec)
    assert controller.expert is None and not hasattr(controller, "disturbance_estimate")
    controller.reset(seed=2)
    env.reset(seed=2)
    for _ in range(50):
        m = env.unwrapped.measurement
        u = controller.act(m)[0]
        a, _ = model.predict(spec.observe(m)[0], deterministic=True)
        # the numpy actor's action, to the float32 rounding of SB3's network
        np.testing.assert_allclose(u, spec.denormalize(np.clip(np.asarray(a, float), -1, 1)), rtol=0,
                                   atol=1e-6 * np.max(spec.input_high))
        _, _, terminated, _, _ = env.step(np.clip(spec.normalize(u), -1, 1).astype(np.float32))
        if terminated:
            break
    with pytest.raises(ValueError, match="do not match"):
        agents.load(run_dir, dataclasses.replace(spec, observation_size=spec.observation_size + 3))


# ---------------------------------------------------------------- Ctrl-C


class _Interrupt:
    at = None  # agent step at which to raise once


class InterruptingCheckpoint(agents.training.CheckpointEvery):
    """The run's checkpoint callback, pressing Ctrl-C once at step ``_Interrupt.at``."""

    def _on_step(self) -> bool:
        keep_going = super()._on_step()
        if _Interrupt.at is not None and self.model.num_timesteps >= _Interrupt.at:
            _Interrupt.at = None
            raise KeyboardInterrupt
        return keep_going


def test_ctrl_c_saves_a_checkpoint_and_resume_finishes(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(agents.training, "CheckpointEvery", InterruptingCheckpoint)
    monkeypatch.setattr(_Interrupt, "at", 130)
    run_dir = tmp_path / "interrupted"
    config = sac(timesteps=200, checkpoint_every=100)
    with pytest.raises(KeyboardInterrupt):
        train(config, run_dir, progress_bar=False)
    ckpt = run_dir / "checkpoints"
    assert (ckpt / "model_130_steps.zip").is_file()
    assert (ckpt / "model_replay_buffer_130_steps.pkl").is_file()
    assert not (run_dir / "model.zip").exists()
    assert latest_checkpoint(run_dir) == (ckpt / "model_130_steps.zip", 130)
    out = capsys.readouterr().out
    assert "130" in out and "resume" in out
    train(RunConfig.load(run_dir), run_dir, resume=True, progress_bar=False)
    model, _ = load_model(run_dir)
    assert model.num_timesteps == 200


# ---------------------------------------------------------------- train.py arguments


@pytest.mark.parametrize(
    "argv, word",
    [
        (["--algo", "foo"], "algorithm"),
        (["--beta", "2"], "beta"),
        (["--beta", "0"], "beta"),
        (["--timesteps", "0"], "timesteps"),
        (["--env", "nope"], "env id"),
        (["--env", "uavgym/QuadrotorAttitude-Residual-v0"], "plain env id"),
        (["--expert", "nope"], "expert"),
        (["--n-envs", "0"], "n_envs"),
        (["--train-scenario", "nope"], "train_scenario"),
        (["--eval-scenario", "nope"], "eval_scenario"),
    ],
)
def test_train_script_rejects_bad_arguments_before_training(argv, word, tmp_path, monkeypatch, capsys):
    def no_training(*args, **kwargs):
        raise AssertionError("training started")

    monkeypatch.setattr(agents.training, "train", no_training)
    rc = train_script.main(argv + ["--out", str(tmp_path / "runs"), "--no-progress"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "error" in err and word in err
    assert not (tmp_path / "runs").exists()  # nothing was created


def test_train_script_refuses_an_existing_run_dir(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(agents.training, "train", lambda *a, **k: pytest.fail("training started"))
    (tmp_path / "runs" / "taken").mkdir(parents=True)
    assert train_script.main(["--out", str(tmp_path / "runs"), "--name", "taken"]) == 2
    assert "exists" in capsys.readouterr().err


def test_train_script_rejects_non_numbers_through_argparse(capsys):
    with pytest.raises(SystemExit) as err:
        train_script.main(["--timesteps", "lots"])
    assert err.value.code == 2
    assert "--timesteps" in capsys.readouterr().err


def test_train_script_resume_of_a_missing_run_is_a_clean_error(tmp_path, capsys):
    assert train_script.main(["--resume", str(tmp_path / "nothing-here")]) == 2
    assert "error" in capsys.readouterr().err


# ---------------------------------------------------------------- the controller without training


class FakeModel:
    """Stands in for an SB3 model: a fixed deterministic map from observation to action, counting calls."""

    def __init__(self, obs_size, n_actions=3):
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (obs_size,), np.float32)
        self.action_space = gym.spaces.Box(-1, 1, (n_actions,), np.float32)
        self.W = np.random.default_rng(0).normal(scale=0.3, size=(obs_size, n_actions))
        self.calls = 0

    def predict(self, obs, deterministic=False):
        assert deterministic
        self.calls += 1
        obs = np.asarray(obs, dtype=np.float64).reshape(-1, self.W.shape[0])
        return np.tanh(obs @ self.W).astype(np.float32), None


def test_trained_controller_holds_its_action_like_the_wrapper():
    # action_repeat = 3: the controller must reproduce the residual wrapper's episode, bit for bit
    from uavgym.scenarios.quadrotor_attitude import SCENARIOS
    from uavgym.wrappers.residual import ResidualWrapper

    scenario = dataclasses.replace(SCENARIOS["randomized"], name="short", duration=0.6)
    config = RunConfig(action_repeat=3, beta=0.4)
    wrapped = ResidualWrapper(gym.make(ENV_ID, scenario=scenario), expert=lambda s, n: FiniteTimeBackstepping(s, n),
                              beta=0.4, action_repeat=3)
    agent = FakeModel(24)
    obs, _ = wrapped.reset(seed=5)
    reference = []
    while True:
        a, _ = agent.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = wrapped.step(a[0])
        reference.append(info["applied_input"])
        if terminated or truncated:
            break
    assert len(reference) == 20

    env = gym.make(ENV_ID, scenario=scenario)
    spec = env.unwrapped.control_spec
    model = FakeModel(24)
    controller = TrainedController(model, config, spec)
    controller.reset(seed=5)
    env.reset(seed=5)
    applied = []
    for _ in range(60):
        u = controller.act(env.unwrapped.measurement)[0]
        *_, info = env.step(np.clip(spec.normalize(u), -1, 1).astype(np.float32))
        applied.append(info["applied_input"])
    assert model.calls == 20  # one decision per 3 control periods
    np.testing.assert_array_equal(np.stack(applied)[2::3], np.stack(reference))


def test_trained_controller_restarts_its_hold_at_a_new_episode():
    env = plain_env("paper")
    spec = env.unwrapped.control_spec
    model = FakeModel(24)
    controller = TrainedController(model, RunConfig(action_repeat=4, beta=0.2), spec)
    controller.reset()
    env.reset(seed=0)
    for _ in range(2):
        controller.act(env.unwrapped.measurement)
        env.step(np.zeros(3, np.float32))
    assert model.calls == 1
    env.reset(seed=0)  # first=True at the next measurement: the policy decides again at once
    controller.act(env.unwrapped.measurement)
    assert model.calls == 2


def test_trained_controller_refuses_a_model_of_the_wrong_kind():
    spec = plain_env().unwrapped.control_spec
    with pytest.raises(ValueError, match="pure"):
        TrainedController(FakeModel(24), RunConfig(residual=False), spec)  # residual-sized model, pure config
    with pytest.raises(ValueError, match="residual"):
        TrainedController(FakeModel(21), RunConfig(residual=True), spec)


@pytest.mark.parametrize("env_id", ["uavgym/QuadrotorAttitude-v0", "uavgym/QuadrotorTrajectory-v0", "uavgym/QuadrotorDelay-v0",
                                    "uavgym/SlungLoad-v0", "uavgym/FixedWingAttitude-v0"])
def test_reward_overrides_reach_every_env(env_id):
    from agents.config import make_env

    config = RunConfig(env_id=env_id, residual=False, error_scale=0.123, error_shape="exponential")
    config.validate()  # fills in the env's default scenario
    env = make_env(config)
    weights = env.unwrapped.batch.reward_weights
    assert (weights.error_scale, weights.error_shape) == (0.123, "exponential")
    assert weights.effort == env.unwrapped.default_reward.effort  # the other fields stay the env's
    assert config.train_scenario == env.unwrapped.scenario.name


def test_a_run_logs_the_paper_metrics_on_held_out_seeds_to_tensorboard(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    config = RunConfig(timesteps=64, n_envs=4, monitor_every=32, monitor_seeds=1, checkpoint_every=64,
                       hyperparams=dict(n_steps=8, batch_size=16, n_epochs=1))
    train(config, tmp_path / "run", progress_bar=False)
    (events,) = {p.parent for p in (tmp_path / "run" / "tb").rglob("events.out.tfevents.*")}
    acc = EventAccumulator(str(events))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {"monitor/ss_rms_rad", "monitor/expert_ss_rms_rad", "monitor/diverged"} <= tags
    steps = [e.step for e in acc.Scalars("monitor/ss_rms_rad")]
    assert steps == [32, 64]  # every monitor_every agent steps
    # the expert's line is the expert on the monitoring seed
    from baselines import make_controller
    from uavgym.evaluation import evaluate

    expert = evaluate(ENV_ID, {"paper": lambda spec, n=1: make_controller(ENV_ID, "paper", spec, n)},
                      scenario="randomized", seeds=config.monitor_seed_range)
    assert acc.Scalars("monitor/expert_ss_rms_rad")[0].value == pytest.approx(expert.values["paper"]["ss_rms_rad"][0], rel=1e-5)
