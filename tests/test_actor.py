"""The numpy actor (agents/actor.py) computes the SB3 policy's deterministic action, and its reader of
policy.pth gives torch's own tensors; evaluating a run imports no torch."""

import io
import pickle
import subprocess
import sys
import textwrap
import zipfile

import gymnasium as gym
import numpy as np
import pytest
import torch

from agents.actor import ACTIVATIONS, DEFAULT_ACTIVATION, DEFAULT_NET_ARCH, Actor, architecture, read_state
from agents.algorithms import ALGORITHMS
from agents.config import RunConfig

OBS = gym.spaces.Box(-np.inf, np.inf, (7,), dtype=np.float32)
ACT = gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)


def sb3_policy(algo, policy_kwargs=None, action_space=ACT):
    """An SB3 MlpPolicy with its weights moved off initialisation (so the output layers matter), by about
    their own scale (0.3 / sqrt(fan-in)), so the pre-activations stay of order one as in a trained policy."""
    policy = ALGORITHMS[algo].policy_aliases["MlpPolicy"](OBS, action_space, lambda _: 1e-3, **(policy_kwargs or {}))
    generator = torch.Generator().manual_seed(3)
    with torch.no_grad():
        for parameter in policy.parameters():
            scale = 0.3 / np.sqrt(parameter.shape[1]) if parameter.ndim == 2 else 0.3
            parameter.add_(scale * torch.randn(parameter.shape, generator=generator))
    return policy.eval()


def observations(n=3000):
    rng = np.random.default_rng(11)
    return (rng.normal(size=(n, OBS.shape[0])) * np.geomspace(0.01, 10.0, n)[:, None]).astype(np.float32)


def saved(policy, tmp_path):
    """A model.zip holding only the policy.pth SB3 writes (``torch.save`` of the state dict)."""
    buffer = io.BytesIO()
    torch.save(policy.state_dict(), buffer)
    path = tmp_path / "model.zip"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("policy.pth", buffer.getvalue())
    return path


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_read_state_gives_torchs_tensors(algo, tmp_path):
    policy = sb3_policy(algo)
    state = read_state(saved(policy, tmp_path))
    reference = policy.state_dict()
    assert list(state) == list(reference)
    for name, tensor in reference.items():
        assert state[name].dtype == np.float32 and state[name].flags.writeable
        np.testing.assert_array_equal(state[name], tensor.numpy())


@pytest.mark.parametrize(
    "algo, policy_kwargs",
    [("ppo", None), ("sac", None), ("td3", None),
     ("ppo", dict(net_arch=dict(pi=[16, 8], vf=[4]), activation_fn="elu")),
     ("sac", dict(net_arch=[32], activation_fn="leaky_relu")),
     ("td3", dict(net_arch=dict(pi=[24, 24, 24], qf=[8]), activation_fn="tanh"))],
)
def test_actor_acts_as_sb3_predict(algo, policy_kwargs, tmp_path):
    from agents.policy import policy_architecture

    given = policy_kwargs or {}
    policy = sb3_policy(algo, policy_architecture(given, algo))
    arch = architecture(given, algo)
    actor = Actor.from_state(read_state(saved(policy, tmp_path)), algo, arch, OBS, ACT, "test")
    obs = observations()
    expected, _ = policy.predict(obs, deterministic=True)
    actions, _ = actor.predict(obs)
    assert actions.shape == expected.shape and np.ptp(expected, axis=0).min() > 0.1  # the actions vary
    np.testing.assert_allclose(actions, expected, rtol=0, atol=2e-6)  # float32 rounding of SB3's path
    # the wrong activation would be far off
    wrong = Actor.from_state(read_state(saved(policy, tmp_path)), algo, arch, OBS, ACT, "test")
    wrong.activation = ACTIVATIONS["tanh" if arch.activation == "relu" else "relu"]
    assert np.abs(wrong(obs) - expected).max() > 0.01


def test_actor_maps_to_a_bounded_action_space_as_sb3_does(tmp_path):
    space = gym.spaces.Box(np.array([-2, 0, 1], dtype=np.float32), np.array([2, 1, 5], dtype=np.float32))
    for algo in ("ppo", "sac", "td3"):
        policy = sb3_policy(algo, action_space=space)
        actor = Actor.from_state(read_state(saved(policy, tmp_path)), algo, architecture({}, algo), OBS, space, "t")
        obs = observations(500)
        np.testing.assert_allclose(actor(obs), policy.predict(obs, deterministic=True)[0], rtol=0, atol=1e-5)


def test_the_actor_knows_every_activation_a_config_may_name():
    from agents import hyperparameters
    from agents.policy import ACTIVATIONS as TORCH_ACTIVATIONS

    assert set(ACTIVATIONS) == set(hyperparameters.ACTIVATIONS) == set(TORCH_ACTIVATIONS)
    x = np.linspace(-3.0, 3.0, 61)
    for name, function in ACTIVATIONS.items():
        expected = TORCH_ACTIVATIONS[name]()(torch.from_numpy(x)).numpy()
        np.testing.assert_allclose(function(x), expected, rtol=0, atol=1e-12, err_msg=name)


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_the_defaults_are_sb3s(algo):
    policy = ALGORITHMS[algo].policy_aliases["MlpPolicy"](OBS, ACT, lambda _: 1e-3)
    actor = policy if algo == "ppo" else policy.actor
    net = {"ppo": lambda: policy.mlp_extractor.policy_net, "sac": lambda: actor.latent_pi, "td3": lambda: actor.mu}[algo]()
    linear = [m.out_features for m in net if isinstance(m, torch.nn.Linear)]
    if algo == "td3":
        linear = linear[:-1]  # the output layer
    assert linear == DEFAULT_NET_ARCH[algo]
    activation = next(m for m in net if not isinstance(m, torch.nn.Linear))
    assert type(activation).__name__.lower() == DEFAULT_ACTIVATION[algo]


def torch_zip(pickled: bytes, storages: dict[str, bytes]) -> bytes:
    """A torch zip file with our own data.pkl and storages."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        archive.writestr("archive/data.pkl", pickled)
        archive.writestr("archive/byteorder", "little")
        for key, raw in storages.items():
            archive.writestr(f"archive/data/{key}", raw)
    return buffer.getvalue()


class Rebuild:
    """Pickles as torch._utils._rebuild_tensor_v2 of storage '0' with the given offset, size and stride."""

    def __init__(self, numel, offset, size, stride, storage="FloatStorage"):
        self.args = (numel, offset, size, stride, storage)

    def __reduce__(self):
        import torch._utils

        numel, offset, size, stride, storage = self.args
        return torch._utils._rebuild_tensor_v2, (StoragePid(storage, numel), offset, size, stride, False, {})


class StoragePid:
    def __init__(self, storage, numel):
        self.storage, self.numel = storage, numel


class TorchPickler(pickle.Pickler):
    def persistent_id(self, obj):
        if isinstance(obj, StoragePid):
            return ("storage", getattr(torch, obj.storage), "0", "cpu", obj.numel)
        return None


def pickled(obj):
    buffer = io.BytesIO()
    TorchPickler(buffer, protocol=2).dump(obj)
    return buffer.getvalue()


@pytest.mark.parametrize(
    "weights, match",
    [
        pytest.param({"w": Rebuild(4, 0, (2, 2), (2, 1))}, None, id="a well-formed tensor reads"),
        pytest.param({"w": Rebuild(4, 1, (2, 2), (2, 1))}, "reaches past its storage", id="offset past the end"),
        pytest.param({"w": Rebuild(4, 0, (2, 3), (3, 1))}, "reaches past its storage", id="stride past the end"),
        pytest.param({"w": Rebuild(5, 0, (2, 2), (2, 1))}, "holds 16 bytes, not 5", id="storage size"),
        pytest.param({"w": Rebuild(4, 0, (2, 2), (2, -1))}, "malformed", id="negative stride"),
        pytest.param({"w": Rebuild(2, 0, (2,), (1,), "BFloat16Storage")}, "torch.BFloat16Storage", id="bfloat16"),
        pytest.param({"w": np.zeros(2)}, "numpy.core.multiarray._reconstruct", id="a numpy pickle"),
    ],
)
def test_read_state_refuses_malformed_tensors_in_one_line(weights, match, tmp_path):
    path = tmp_path / "model.zip"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("policy.pth", torch_zip(pickled(weights), {"0": np.arange(4, dtype="<f4").tobytes()}))
    if match is None:
        np.testing.assert_array_equal(read_state(path)["w"], [[0.0, 1.0], [2.0, 3.0]])
        return
    with pytest.raises(ValueError) as err:
        read_state(path)
    message = str(err.value)
    assert "policy.pth" in message and "\n" not in message
    assert match.split(".")[-1] in message


def test_evaluating_a_run_imports_no_torch(tmp_path):
    """``uavgym evaluate`` of a trained run: numpy acting, torch and stable-baselines3 never imported."""
    import agents

    config = RunConfig()
    config.validate()
    env = agents.config.make_env(config)
    policy = ALGORITHMS["ppo"].policy_aliases["MlpPolicy"](env.observation_space, env.action_space, lambda _: 1e-3,
                                                         net_arch=[64, 64])
    run_dir = tmp_path / "run"
    config.save(run_dir)
    saved(policy, run_dir)
    code = textwrap.dedent(f"""
        import sys
        from harness.cli import main
        status = main(["evaluate", "--controllers", "paper", {str(run_dir)!r}, "--seeds", "1"])
        print(status, "torch" in sys.modules, "stable_baselines3" in sys.modules)
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.stdout.split()[-3:] == ["0", "False", "False"], proc.stderr
    assert "| run |" in proc.stdout
