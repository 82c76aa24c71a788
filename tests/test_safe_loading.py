"""Loading a run directory runs no code from it (issue 16): the policy is rebuilt from config.json and only
tensors are read from model.zip, so payloads planted in model.zip never run; the loaded policy acts as
SB3's own load of the same file. Resume unpickles only checkpoint files whose SHA-256 was recorded when
they were written, and a checkpoint keeps only the newest replay buffer."""

import base64
import contextlib
import hashlib
import io
import json
import os
import pickle
import shutil
import zipfile

import gymnasium as gym
import numpy as np
import pytest
import torch

import agents
import agents.training
import train as train_script
from agents.algorithms import ALGORITHMS, policy_kwargs_for
from agents.checkpoints import MANIFEST, CheckpointError, verify
from agents.config import RunConfig
from agents.config import make_env
from agents.controller import TrainedController
from agents.policy import build_policy, load_policy, policy_architecture
from agents.training import CheckpointEvery, checkpoint_to_resume, save_checkpoint

ENV_ID = "uavgym/QuadrotorAttitude-v0"
SMALL = {
    "sac": dict(buffer_size=500, learning_starts=32, batch_size=32),
    "td3": dict(buffer_size=500, learning_starts=32, batch_size=32),
    "ppo": dict(n_steps=64, batch_size=32, n_epochs=1),
}
"""Settings for runs of a few dozen steps; the architecture comes from the run's config as in training."""


class Payload:
    """Unpickling this object creates the directory ``marker``: the side effect a test checks."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return os.mkdir, (self.marker,)


@pytest.fixture(scope="module", autouse=True)
def one_torch_thread():
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def new_model(config, **overrides):
    """A model of ``config``'s algorithm in the env it trains in, with the run's policy architecture."""
    config.validate()
    kwargs = dict(policy_kwargs=policy_architecture(policy_kwargs_for(config), config.algo), **SMALL[config.algo])
    kwargs.update(overrides)
    return ALGORITHMS[config.algo]("MlpPolicy", make_env(config), seed=0, device="cpu", **kwargs)


def write_run(run_dir, config, **overrides):
    """A run directory as ``train.py`` leaves it: config.json and the model.zip of a model that stepped
    and learned a little (so SB3 writes every serialized entry), its weights then moved off any fresh
    initialisation (so a loader that skipped them could not match)."""
    model = new_model(config, **overrides)
    model.learn(64)
    generator = torch.Generator().manual_seed(1)
    with torch.no_grad():
        for parameter in model.policy.parameters():
            parameter.add_(0.3 * torch.randn(parameter.shape, generator=generator))
    config.save(run_dir)
    model.save(run_dir / "model.zip")
    return run_dir


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One residual run directory per algorithm."""
    root = tmp_path_factory.mktemp("runs")
    return {algo: write_run(root / algo, RunConfig(algo=algo)) for algo in ALGORITHMS}


def spec():
    return gym.make(ENV_ID).unwrapped.control_spec


def observations(policy, n=4000):
    """Observations from small to saturating magnitudes."""
    rng = np.random.default_rng(7)
    size = policy.observation_space.shape[0]
    return (rng.normal(size=(n, size)) * np.geomspace(0.01, 30.0, n)[:, None]).astype(np.float32)


def rewrite_zip(source, target, replace):
    """Copy the zip ``source`` to ``target`` with the entries of ``replace`` (name -> bytes) swapped in."""
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w") as new:
        for name in old.namelist():
            new.writestr(name, replace.get(name, old.read(name)))


def serialized(payload):
    """A ``data`` entry as SB3 writes the objects it cloudpickles, carrying ``payload``."""
    return {":type:": "<class 'object'>", ":serialized:": base64.b64encode(pickle.dumps(payload)).decode()}


def torch_bytes(obj):
    buffer = io.BytesIO()
    torch.save(obj, buffer)
    return buffer.getvalue()


def copy_run(source, target, replace):
    """A copy of the run directory ``source`` whose model.zip has the entries of ``replace`` swapped in."""
    shutil.copytree(source, target)
    rewrite_zip(source / "model.zip", target / "model.zip", replace)
    return target


# ---------------------------------------------------------------- the loaded policy acts as SB3's load


@pytest.mark.parametrize("algo", ["sac", "td3", "ppo"])
def test_loaded_policy_acts_like_sb3_load(runs, algo):
    policy, config = load_policy(runs[algo])
    assert config.algo == algo
    reference = ALGORITHMS[algo].load(runs[algo] / "model.zip", device="cpu")
    obs = observations(policy)
    actions, _ = policy.predict(obs, deterministic=True)
    np.testing.assert_array_equal(actions, reference.predict(obs, deterministic=True)[0])
    assert actions.shape == (len(obs), 3) and np.ptp(actions, axis=0).min() > 0.1  # the actions do vary
    fresh, _ = build_policy(config).predict(obs, deterministic=True)
    assert not np.allclose(fresh, actions)  # the equality above needed the file's weights
    # and the controller (numpy actor) acts as one built on SB3's load, to float32 rounding of the action
    env = gym.make(ENV_ID, scenario="randomized")
    controller, today = agents.load(runs[algo], spec()), TrainedController(reference, config, spec())
    env.reset(seed=4)
    tolerance = 1e-6 * config.beta * np.max(controller.u_max)
    for _ in range(50):
        u = controller.act(env.unwrapped.measurement)
        np.testing.assert_allclose(u, today.act(env.unwrapped.measurement), rtol=0, atol=tolerance)
        env.step(np.clip(controller.spec.normalize(u[0]), -1, 1).astype(np.float32))


# ---------------------------------------------------------------- payloads in model.zip never run


@pytest.mark.parametrize("algo", ["sac", "td3", "ppo"])
def test_a_payload_in_any_serialized_entry_never_runs(runs, algo, tmp_path):
    source = runs[algo]
    data = json.loads(zipfile.ZipFile(source / "model.zip").read("data"))
    entries = [key for key, value in data.items() if isinstance(value, dict) and ":serialized:" in value]
    assert {"policy_class", "observation_space", "action_space", "lr_schedule"} <= set(entries)
    assert len(entries) >= 8
    policy, _ = load_policy(source)
    obs = observations(policy, n=200)
    expected, _ = policy.predict(obs, deterministic=True)
    for key in entries:
        marker = tmp_path / f"ran-{key}"
        poisoned = dict(data, **{key: serialized(Payload(marker))})
        run_dir = copy_run(source, tmp_path / key, {"data": json.dumps(poisoned).encode()})
        controller = agents.load(run_dir, spec())
        assert not marker.exists(), f"the payload in {key} ran"
        # float32 rounding of SB3's predict on observations up to 30 (tests/test_actor.py)
        np.testing.assert_allclose(controller.model.predict(obs, deterministic=True)[0], expected, rtol=0, atol=3e-5)
        # the payload is live: SB3's own load runs it
        with contextlib.suppress(Exception):
            ALGORITHMS[algo].load(run_dir / "model.zip", device="cpu")
        assert marker.exists(), f"the payload in {key} is not one SB3 would run"


def poison_everything(source, target, marker):
    """Every ``data`` entry, and every other entry of model.zip but policy.pth, replaced by a payload."""
    with zipfile.ZipFile(source / "model.zip") as archive:
        data = json.loads(archive.read("data"))
        others = [name for name in archive.namelist() if name not in ("data", "policy.pth")]
    replace = {name: torch_bytes(Payload(marker)) for name in others}
    replace["data"] = json.dumps({key: serialized(Payload(marker)) for key in data}).encode()
    return copy_run(source, target, replace)


def test_payloads_everywhere_but_the_weights_are_ignored_by_load_and_evaluate(runs, tmp_path, capsys):
    from harness.cli import main

    marker = tmp_path / "ran"
    run_dir = poison_everything(runs["sac"], tmp_path / "poisoned", marker)
    agents.load(run_dir, spec())
    assert main(["evaluate", "--env", ENV_ID, "--controllers", "paper", str(run_dir), "--seeds", "1"]) == 0
    assert "poisoned" in capsys.readouterr().out  # the run was evaluated
    assert not marker.exists()


@pytest.mark.parametrize(
    "make_weights",
    [
        pytest.param(lambda marker: torch_bytes(Payload(marker)), id="torch-saved payload"),
        pytest.param(lambda marker: torch_bytes({"actor.mu.weight": Payload(marker)}), id="payload in a dict"),
        pytest.param(lambda marker: pickle.dumps({"actor.mu.weight": Payload(marker)}, protocol=2), id="plain pickle"),
        pytest.param(lambda marker: torch_bytes([torch.zeros(3)]), id="list of tensors"),
        pytest.param(lambda marker: torch_bytes({"actor.mu.weight": 1.0}), id="dict of floats"),
        pytest.param(lambda marker: torch_bytes({0: torch.zeros(3)}), id="int keys"),
        pytest.param(lambda marker: torch_bytes({"actor.mu.weight": torch.zeros(3, 64).to_sparse()}), id="sparse"),
        pytest.param(lambda marker: b"not a tensor file", id="garbage"),
    ],
)
def test_a_policy_pth_that_is_not_a_tensor_dict_is_refused(runs, tmp_path, make_weights, capsys):
    from harness.cli import main

    marker = tmp_path / "ran"
    run_dir = copy_run(runs["sac"], tmp_path / "bad", {"policy.pth": make_weights(marker)})
    with pytest.raises(ValueError, match="policy.pth") as err:
        agents.load(run_dir, spec())
    assert "\n" not in str(err.value)
    assert main(["evaluate", "--env", ENV_ID, "--controllers", str(run_dir), "--seeds", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("uavgym evaluate: error: ") and "policy.pth" in err and err.count("\n") == 1
    assert not marker.exists()


def test_weights_that_do_not_fit_the_configured_policy_are_refused(runs, tmp_path):
    state = torch.load(io.BytesIO(zipfile.ZipFile(runs["sac"] / "model.zip").read("policy.pth")), weights_only=True)
    missing = dict(state)
    del missing["actor.mu.weight"]
    wrong_shape = dict(state, **{"actor.mu.weight": torch.zeros(2, 64)})
    wrong_dtype = dict(state, **{"actor.mu.weight": state["actor.mu.weight"].double()})
    for name, weights, match in [("missing", missing, "missing"), ("shape", wrong_shape, "actor.mu.weight"),
                                 ("dtype", wrong_dtype, "float64")]:
        run_dir = copy_run(runs["sac"], tmp_path / name, {"policy.pth": torch_bytes(weights)})
        with pytest.raises(ValueError, match=match):
            agents.load(run_dir, spec())
    # the config names another algorithm than the weights were trained with
    run_dir = tmp_path / "td3-config"
    shutil.copytree(runs["sac"], run_dir)
    RunConfig(algo="td3").save(run_dir)
    with pytest.raises(ValueError, match="does not fit the td3 policy"):
        agents.load(run_dir, spec())
    # or another architecture: weights of a [32, 32] network, a config whose architecture is the default
    run_dir = write_run(tmp_path / "narrow", RunConfig(algo="sac"), policy_kwargs=dict(net_arch=[32, 32]))
    with pytest.raises(ValueError, match="needs"):
        agents.load(run_dir, spec())


def test_model_zip_that_is_not_a_zip_or_has_no_weights_is_refused(runs, tmp_path):
    run_dir = tmp_path / "not-zip"
    shutil.copytree(runs["ppo"], run_dir)
    (run_dir / "model.zip").write_bytes(pickle.dumps(Payload(tmp_path / "ran")))
    with pytest.raises(ValueError, match="not a zip"):
        agents.load(run_dir, spec())
    run_dir = tmp_path / "no-weights"
    shutil.copytree(runs["ppo"], run_dir)
    with zipfile.ZipFile(run_dir / "model.zip", "w") as archive:
        archive.writestr("data", "{}")
    with pytest.raises(ValueError, match="no policy.pth"):
        agents.load(run_dir, spec())
    assert not (tmp_path / "ran").exists()


# ---------------------------------------------------------------- the config that rebuilds the policy


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(algo="a2c"), "unknown algorithm 'a2c'"),
        (dict(hyperparams=dict(policy_kwargs=dict(net_arch=[64, -1]))), "net_arch"),
        (dict(hyperparams=dict(policy_kwargs=dict(net_arch=[64, 64], activation_fn="os.system"))), "activation_fn"),
        (dict(hyperparams=dict(policy_kwargs=dict(net_arch=[64], features_extractor_class="x"))), "features_extractor"),
    ],
)
def test_a_config_naming_an_unknown_algorithm_or_architecture_is_refused(runs, tmp_path, change, match, capsys):
    from harness.cli import main

    run_dir = tmp_path / "run"
    shutil.copytree(runs["sac"], run_dir)
    config = json.loads((run_dir / "config.json").read_text())
    (run_dir / "config.json").write_text(json.dumps(dict(config, **change)))
    with pytest.raises(ValueError, match=match):
        agents.load(run_dir, spec())
    assert main(["evaluate", "--env", ENV_ID, "--controllers", str(run_dir), "--seeds", "1"]) == 2
    assert match in capsys.readouterr().err


@pytest.mark.parametrize(
    "policy_kwargs, field",
    [
        (dict(net_arch=[64, -1]), "net_arch"),
        (dict(net_arch=[64, 0]), "net_arch"),
        (dict(net_arch=[64.0]), "net_arch"),
        (dict(net_arch=[True]), "net_arch"),
        (dict(net_arch="64,64"), "net_arch"),
        (dict(net_arch=dict(pi=[64], vf=[64])), "net_arch has unknown head 'vf'"),
        (dict(net_arch=dict(pi=[64], qf=[-3])), "net_arch['qf']"),
        (dict(net_arch=[64], activation_fn="gelu"), "activation_fn"),
        (dict(net_arch=[64], activation_fn="os.system"), "activation_fn"),
        (dict(net_arch=[64], activation_fn=torch.nn.Module), "activation_fn"),
        (dict(net_arch=[64], use_sde=True), "use_sde"),
        (dict(net_arch=[64], log_std_init="-2"), "log_std_init"),
        (dict(net_arch=[64], log_std_init=float("nan")), "log_std_init"),
        (dict(net_arch=[64], ortho_init=1), "ortho_init"),
        (dict(net_arch=[64], features_extractor_class="builtins.eval"), "features_extractor_class"),
        ([64, 64], "policy_kwargs"),
    ],
)
def test_an_unknown_architecture_is_refused(policy_kwargs, field):
    with pytest.raises(ValueError) as err:
        policy_architecture(policy_kwargs, "sac")
    assert field in str(err.value) and "\n" not in str(err.value)


def test_the_allowed_architectures_build():
    config = RunConfig(algo="ppo")
    config.validate()
    architecture = dict(net_arch=dict(pi=[16], vf=[8, 8]), activation_fn="tanh")
    config.hyperparams = dict(config.hyperparams, policy_kwargs=architecture)
    policy = build_policy(config)
    assert [m.out_features for m in policy.mlp_extractor.value_net if isinstance(m, torch.nn.Linear)] == [8, 8]
    assert isinstance(policy.mlp_extractor.policy_net[1], torch.nn.Tanh)
    # the class itself, as Python hyperparameters give it, SB3's own use_sde=False entry, and the keys that
    # only initialise parameters the loaded tensors replace
    given = dict(net_arch=[32], activation_fn=torch.nn.ELU, use_sde=False, log_std_init=-2.0, ortho_init=False)
    assert policy_architecture(given, "sac") == dict(net_arch=[32], activation_fn=torch.nn.ELU)
    assert policy_architecture(dict(net_arch=dict(pi=[8], qf=[4])), "td3") == dict(net_arch=dict(pi=[8], qf=[4]))


# ---------------------------------------------------------------- checkpoints: hashes, one replay buffer


def manifest(run_dir):
    lines = (run_dir / "checkpoints" / MANIFEST).read_text().splitlines()
    return {name: digest for digest, name in (line.split("  ") for line in lines)}


def sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_save_checkpoint_records_hashes_and_keeps_only_the_latest_replay_buffer(tmp_path):
    run_dir = tmp_path / "run"
    model = new_model(RunConfig(algo="sac"))
    model.learn(40, callback=CheckpointEvery(20, run_dir))
    model.learn(20, reset_num_timesteps=False)
    save_checkpoint(model, run_dir)
    ckpt = run_dir / "checkpoints"
    names = {"model_20_steps.zip", "model_40_steps.zip", "model_60_steps.zip", "model_replay_buffer_60_steps.pkl"}
    assert {p.name for p in ckpt.iterdir()} == names | {MANIFEST}
    assert manifest(run_dir) == {name: sha(ckpt / name) for name in names}
    newest = (ckpt / "model_60_steps.zip", ckpt / "model_replay_buffer_60_steps.pkl")
    assert checkpoint_to_resume(run_dir, "sac") == newest


@pytest.fixture
def checkpointed(tmp_path):
    """A run directory with a SAC checkpoint (model and replay buffer) written by save_checkpoint."""
    run_dir = tmp_path / "run"
    config = RunConfig(algo="sac", timesteps=100)
    model = new_model(config)
    model.learn(40)
    config.save(run_dir)
    save_checkpoint(model, run_dir)
    return run_dir


class TrainingStarted(Exception):
    pass


def resume(run_dir, monkeypatch, capsys):
    """``train.py --resume run_dir`` up to the training itself: (exit code or None, stderr, whether it
    got to training)."""

    def training(*args, **kwargs):
        raise TrainingStarted

    monkeypatch.setattr(agents.training, "train", training)
    try:
        return train_script.main(["--resume", str(run_dir), "--no-progress"]), capsys.readouterr().err, False
    except TrainingStarted:
        return None, capsys.readouterr().err, True


def test_resume_of_an_intact_checkpoint_passes_the_hash_check(checkpointed, monkeypatch, capsys):
    assert resume(checkpointed, monkeypatch, capsys)[2]


@pytest.mark.parametrize("target", ["model_40_steps.zip", "model_replay_buffer_40_steps.pkl"])
def test_resume_refuses_a_checkpoint_whose_hash_does_not_match(checkpointed, target, tmp_path, monkeypatch, capsys):
    path = checkpointed / "checkpoints" / target
    marker = tmp_path / "ran"
    if target.endswith(".zip"):  # the swapped checkpoint carries a payload in its data
        data = json.loads(zipfile.ZipFile(path).read("data"))
        swapped = tmp_path / "swapped.zip"
        rewrite_zip(path, swapped, {"data": json.dumps(dict(data, lr_schedule=serialized(Payload(marker))))})
        shutil.move(swapped, path)
    else:
        path.write_bytes(pickle.dumps(Payload(marker)))
    with pytest.raises(CheckpointError, match=target):
        verify(path)
    rc, err, started = resume(checkpointed, monkeypatch, capsys)
    assert (rc, started) == (2, False)
    assert err.startswith("train.py: error: ") and target in err and err.count("\n") == 1
    with pytest.raises(CheckpointError, match="does not match"):
        agents.training.resume_model(RunConfig.load(checkpointed), None, checkpointed)
    assert not marker.exists()


def test_resume_of_a_damaged_newest_checkpoint_names_an_intact_older_one(checkpointed, monkeypatch, capsys):
    from agents.checkpoints import record

    ckpt = checkpointed / "checkpoints"
    for old, new in (("model_40_steps.zip", "model_90_steps.zip"),
                     ("model_replay_buffer_40_steps.pkl", "model_replay_buffer_90_steps.pkl")):
        shutil.copy(ckpt / old, ckpt / new)
        record(ckpt / new)
    newest = ckpt / "model_90_steps.zip"
    newest.write_bytes(newest.read_bytes()[: newest.stat().st_size // 2])  # truncated after it was written
    rc, err, started = resume(checkpointed, monkeypatch, capsys)
    assert (rc, started) == (2, False) and err.count("\n") == 1
    assert "model_90_steps.zip does not match" in err
    assert "the older checkpoint model_40_steps.zip is intact: move model_90_steps.zip" in err
    older = ckpt / "model_40_steps.zip"
    older.write_bytes(older.read_bytes()[:100])
    rc, err, _ = resume(checkpointed, monkeypatch, capsys)
    assert rc == 2 and "no older checkpoint is intact" in err and err.count("\n") == 1


def test_resume_refuses_a_checkpoint_missing_from_the_manifest(checkpointed, monkeypatch, capsys):
    ckpt = checkpointed / "checkpoints"
    shutil.copy(ckpt / "model_40_steps.zip", ckpt / "model_90_steps.zip")  # newer, never recorded
    shutil.copy(ckpt / "model_replay_buffer_40_steps.pkl", ckpt / "model_replay_buffer_90_steps.pkl")
    rc, err, started = resume(checkpointed, monkeypatch, capsys)
    assert (rc, started) == (2, False)
    assert "model_90_steps.zip has no SHA-256" in err and err.count("\n") == 1
    (ckpt / MANIFEST).write_text("not a manifest\n")
    (ckpt / "model_90_steps.zip").unlink()
    rc, err, _ = resume(checkpointed, monkeypatch, capsys)
    assert rc == 2 and f"{MANIFEST}: line 1" in err
    (ckpt / MANIFEST).unlink()
    rc, err, _ = resume(checkpointed, monkeypatch, capsys)
    assert rc == 2 and "model_40_steps.zip has no SHA-256" in err
