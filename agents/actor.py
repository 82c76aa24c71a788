"""A trained policy's deterministic action in numpy, from the tensors of its ``model.zip``, without torch.

Evaluation (:mod:`agents.controller`) and the training monitor (:mod:`agents.monitor`) act through
:class:`Actor` instead of stable-baselines3's ``predict``. It computes the same network function, the
actor of SB3's ``MlpPolicy`` with its deterministic output, in three shapes:

- PPO (``ActorCriticPolicy``): ``a = clip(W_out h + b_out, low, high)`` with
  ``h = act(W_k ... act(W_1 o + b_1) ... + b_k)`` (``mlp_extractor.policy_net.<2i>``, ``action_net``); the
  Gaussian's mean, clipped to the action space as SB3's ``predict`` clips it;
- SAC: ``a = unscale(tanh(W_mu h + b_mu))`` (``actor.latent_pi.<2i>``, ``actor.mu``), the squashed mean;
- TD3: ``a = unscale(tanh(W_k h + b_k))`` (``actor.mu.<2i>``, the last Linear followed by Tanh),

where ``unscale(y) = low + (y + 1) (high - low) / 2``. The arithmetic is float64 on the float32 weights, so
an action differs from SB3's float32 ``predict`` by its rounding, about 1e-7 of the action
(tests/test_actor.py). What it saves: importing torch (1.5-2 s of every ``uavgym evaluate`` of a run) and
about 0.4 ms per call of SB3's tensor conversion and distribution objects (the monitor's evaluations were a
quarter of the default ``train.py`` run).

:func:`read_state` reads a ``policy.pth`` (torch's zip serialization) into numpy arrays with an
unpickler that builds only ordered dicts and dense tensors; any other object in the file is refused before
it is built, so no code from a run directory runs.
"""

from __future__ import annotations

import collections
import io
import math
import pickle
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np

POLICY_WEIGHTS = "policy.pth"
"""The entry of ``model.zip`` that holds the policy's parameters (SB3 writes it with ``torch.save``)."""

DEFAULT_NET_ARCH = {"ppo": [64, 64], "sac": [256, 256], "td3": [400, 300]}
"""The actor's hidden layers of SB3's ``MlpPolicy`` where ``policy_kwargs`` names no ``net_arch`` (SB3's
defaults; tests/test_actor.py checks them against the policies SB3 builds)."""

DEFAULT_ACTIVATION = {"ppo": "tanh", "sac": "relu", "td3": "relu"}
"""SB3's default ``activation_fn`` of each algorithm's ``MlpPolicy`` (checked the same way)."""

ACTIVATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "tanh": np.tanh,
    "relu": lambda x: np.maximum(x, 0.0),
    "elu": lambda x: np.where(x > 0.0, x, np.expm1(np.minimum(x, 0.0))),
    "leaky_relu": lambda x: np.where(x > 0.0, x, 0.01 * x),
}
"""torch.nn's Tanh, ReLU, ELU (alpha 1) and LeakyReLU (slope 0.01) by the names a run's config gives."""

_NET_ARCH_HEADS = {"sac": {"pi", "qf"}, "td3": {"pi", "qf"}, "ppo": {"pi", "vf"}}
"""The keys of a dict ``net_arch``: actor and critic(s) of each algorithm."""

_STORAGES = {
    "DoubleStorage": "f8", "FloatStorage": "f4", "HalfStorage": "f2", "LongStorage": "i8", "IntStorage": "i4",
    "ShortStorage": "i2", "CharStorage": "i1", "ByteStorage": "u1", "BoolStorage": "?",
}
"""torch's storage classes that a ``policy.pth`` may name, and the numpy dtype (without byte order) of each."""


# ---------------------------------------------------------------- the architecture a config names


@dataclass(frozen=True)
class Architecture:
    """The actor's shape as a run's ``policy_kwargs`` gives it (SB3's default where it gives none).

    :param pi: hidden layer sizes of the actor
    :param activation: the name of the activation between layers (a key of :data:`ACTIVATIONS`)
    :param net_arch: ``net_arch`` as the config gave it (None: SB3's default); the critic's layers are here too
    """

    pi: tuple[int, ...]
    activation: str
    net_arch: list[int] | dict[str, list[int]] | None


def architecture(given: Any, algo: str) -> Architecture:
    """The validated architecture of a run's ``policy_kwargs``; a one-line ValueError names a field that is
    not a list of positive layer sizes (or a dict of such lists per head: ``pi``/``vf`` for PPO,
    ``pi``/``qf`` for SAC and TD3), an activation not in :data:`ACTIVATIONS`, ``use_sde`` other than False,
    an initial value of the wrong type, or any other key.

    :param given: the run's ``policy_kwargs`` (``activation_fn`` as its name)
    :param algo: the run's algorithm
    """
    if not isinstance(given, dict):
        raise ValueError(f"policy_kwargs must be a mapping, got {given!r}")

    def layers(sizes: Any, field: str) -> list[int]:
        if not (isinstance(sizes, list) and all(type(n) is int and n >= 1 for n in sizes)):
            raise ValueError(f"{field} must be a list of positive integers, got {sizes!r}")
        return list(sizes)

    net_arch: list[int] | dict[str, list[int]] | None = None
    pi = list(DEFAULT_NET_ARCH[algo])
    activation = DEFAULT_ACTIVATION[algo]
    for key, value in given.items():
        if key == "net_arch":
            if isinstance(value, dict):
                heads = _NET_ARCH_HEADS[algo]
                unknown = sorted(set(value) - heads, key=str)
                if unknown:
                    raise ValueError(f"policy_kwargs.net_arch has unknown head {unknown[0]!r} for {algo}; "
                                     f"heads: {', '.join(sorted(heads))}")
                net_arch = {head: layers(sizes, f"policy_kwargs.net_arch[{head!r}]") for head, sizes in value.items()}
                pi = net_arch.get("pi", [])
            else:
                net_arch = pi = layers(value, "policy_kwargs.net_arch")
        elif key == "activation_fn":
            if not (isinstance(value, str) and value in ACTIVATIONS):
                raise ValueError(f"policy_kwargs.activation_fn must be one of {', '.join(ACTIVATIONS)}, got {value!r}")
            activation = value
        elif key == "log_std_init":
            if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)):
                raise ValueError(f"policy_kwargs.log_std_init must be a finite number, got {value!r}")
        elif key == "ortho_init":
            if not isinstance(value, bool):
                raise ValueError(f"policy_kwargs.ortho_init must be true or false, got {value!r}")
        elif key == "use_sde":
            if value is not False:
                raise ValueError(f"policy_kwargs.use_sde must be False (gSDE is not supported), got {value!r}")
        else:
            raise ValueError(f"policy_kwargs.{key} is not supported by the policy loader")
    return Architecture(tuple(pi), activation, net_arch)


# ---------------------------------------------------------------- policy.pth as numpy arrays


class _Storage(str):
    """A storage class named in the file (its numpy dtype code), returned in place of torch's class."""


def _rebuild_tensor(storage: np.ndarray, offset: int, size: tuple, stride: tuple, requires_grad: bool,
                    hooks: Any, metadata: Any = None) -> np.ndarray:
    """``torch._utils._rebuild_tensor_v2`` for a dense CPU tensor: a copy of the strided view of its storage."""
    if not (isinstance(storage, np.ndarray) and all(type(v) is int and v >= 0 for v in (offset, *size, *stride))
            and isinstance(size, tuple) and isinstance(stride, tuple) and len(size) == len(stride)):
        raise pickle.UnpicklingError("a tensor record is malformed")
    last = offset + sum((n - 1) * s for n, s in zip(size, stride)) if all(size) else offset - 1
    if last >= storage.size:
        raise pickle.UnpicklingError("a tensor reaches past its storage")
    item = storage.itemsize
    view = np.lib.stride_tricks.as_strided(storage[offset:], shape=size, strides=[s * item for s in stride])
    return np.array(view)


class _TensorUnpickler(pickle.Unpickler):
    """Builds ordered dicts, storages and dense tensors (as numpy arrays) and refuses every other global."""

    def __init__(self, data: bytes, archive: zipfile.ZipFile, prefix: str, byteorder: str) -> None:
        super().__init__(io.BytesIO(data))
        self.archive, self.prefix, self.byteorder = archive, prefix, byteorder

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) == ("collections", "OrderedDict"):
            return collections.OrderedDict
        if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
            return _rebuild_tensor
        if module == "torch" and name in _STORAGES:
            return _Storage(_STORAGES[name])
        raise pickle.UnpicklingError(f"it names {module}.{name}, which is not a dense tensor")

    def persistent_load(self, pid: Any) -> np.ndarray:
        if not (isinstance(pid, tuple) and len(pid) == 5 and pid[0] == "storage" and isinstance(pid[1], _Storage)
                and isinstance(pid[2], str) and isinstance(pid[3], str) and type(pid[4]) is int):
            raise pickle.UnpicklingError(f"a storage record is malformed: {pid!r:.60}")
        _, code, key, _, numel = pid  # the location (cpu, cuda:0) is where it was saved from; read to the CPU
        try:
            raw = self.archive.read(f"{self.prefix}/data/{key}")
        except KeyError:
            raise pickle.UnpicklingError(f"storage {key} is missing") from None
        dtype = np.dtype(code).newbyteorder(self.byteorder)
        if len(raw) != numel * dtype.itemsize:
            raise pickle.UnpicklingError(f"storage {key} holds {len(raw)} bytes, not {numel} elements")
        return np.frombuffer(raw, dtype=dtype).astype(dtype.newbyteorder("="))


def read_state(path: Path) -> dict[str, np.ndarray]:
    """The parameter arrays of a ``model.zip``: its ``policy.pth`` entry (torch's zip serialization, as
    ``torch.save`` writes a state dict), read without torch. Only ordered dicts, storages and dense tensors are
    built; anything else in the file is refused before it is built. No other entry of ``model.zip`` is read.

    :param path: the ``model.zip``
    :raises ValueError: not a zip, no ``policy.pth``, or a ``policy.pth`` that is not a dict of names to dense
        tensors (one line, naming the file)
    """
    try:
        with zipfile.ZipFile(path) as archive:
            raw = archive.read(POLICY_WEIGHTS)
    except zipfile.BadZipFile as err:
        raise ValueError(f"{path} is not a zip archive: {err}") from None
    except KeyError:
        raise ValueError(f"{path} has no {POLICY_WEIGHTS}") from None
    refusal = f"{path}: {POLICY_WEIGHTS} cannot be loaded as tensors only"
    try:
        inner = zipfile.ZipFile(io.BytesIO(raw))
        pickles = [name for name in inner.namelist() if name.endswith("/data.pkl") and name.count("/") == 1]
        if len(pickles) != 1:
            raise ValueError("it is not a torch zip file")
        prefix = pickles[0].split("/")[0]
        names = set(inner.namelist())
        byteorder = inner.read(f"{prefix}/byteorder").decode() if f"{prefix}/byteorder" in names else "little"
        if byteorder not in ("little", "big"):
            raise ValueError(f"unknown byte order {byteorder!r:.20}")
        unpickler = _TensorUnpickler(inner.read(pickles[0]), inner, prefix, "<" if byteorder == "little" else ">")
        state = unpickler.load()
    except (zipfile.BadZipFile, pickle.UnpicklingError, ValueError, EOFError, TypeError, AttributeError) as err:
        raise ValueError(f"{refusal} ({str(err).splitlines()[0] if str(err) else type(err).__name__})") from None
    if not isinstance(state, dict) or not all(isinstance(k, str) and isinstance(v, np.ndarray) for k, v in state.items()):
        raise ValueError(f"{path}: {POLICY_WEIGHTS} is not a dict of parameter names to dense tensors")
    return dict(state)


# ---------------------------------------------------------------- the actor


def _actor_keys(algo: str, depth: int) -> tuple[list[str], bool]:
    """The state-dict prefixes of the actor's Linear layers (hidden layers, then the output) and whether
    its output is squashed by tanh.

    :param algo: ``ppo``, ``sac`` or ``td3``
    :param depth: number of hidden layers
    """
    hidden = {"ppo": "mlp_extractor.policy_net", "sac": "actor.latent_pi", "td3": "actor.mu"}[algo]
    keys = [f"{hidden}.{2 * i}" for i in range(depth)]
    keys.append({"ppo": "action_net", "sac": "actor.mu", "td3": f"actor.mu.{2 * depth}"}[algo])
    return keys, algo != "ppo"


class Actor:
    """The deterministic action of a trained SB3 ``MlpPolicy`` (module docstring), with the
    ``observation_space``, ``action_space`` and ``predict(obs, deterministic=True)`` of an SB3 policy.

    :param layers: (W, b) of each Linear layer, input first: W (out, in), b (out,)
    :param activation: the name of the activation after each hidden layer (:data:`ACTIVATIONS`)
    :param squash: tanh on the output, then unscaled to the action space (SAC, TD3); else clipped to it (PPO)
    :param observation_space: the policy's observation space
    :param action_space: the policy's action space (a bounded Box)
    """

    def __init__(self, layers: list[tuple[np.ndarray, np.ndarray]], activation: str, squash: bool,
                 observation_space: gym.spaces.Box, action_space: gym.spaces.Box) -> None:
        self.layers = [(np.asarray(w, dtype=float).T.copy(), np.asarray(b, dtype=float)) for w, b in layers]
        self.activation = ACTIVATIONS[activation]
        self.squash = squash
        self.observation_space, self.action_space = observation_space, action_space
        self._low = np.asarray(action_space.low, dtype=float)
        self._high = np.asarray(action_space.high, dtype=float)

    @classmethod
    def from_state(cls, state: dict[str, np.ndarray], algo: str, arch: Architecture,
                   observation_space: gym.spaces.Box, action_space: gym.spaces.Box, source: str) -> "Actor":
        """The actor of a state dict, checked against the architecture the run's config names; a one-line
        ValueError names a missing tensor or one of another shape or dtype.

        :param state: parameter name -> array (float32, as SB3 trains)
        :param algo: the run's algorithm
        :param arch: the run's :class:`Architecture`
        :param observation_space: the space of the env the run trained in
        :param action_space: its action space
        :param source: what to call the weights in messages (their file)
        """
        keys, squash = _actor_keys(algo, len(arch.pi))
        sizes = [observation_space.shape[0], *arch.pi, action_space.shape[0]]
        expected = {}
        for key, (n_in, n_out) in zip(keys, zip(sizes[:-1], sizes[1:])):
            expected[f"{key}.weight"], expected[f"{key}.bias"] = (n_out, n_in), (n_out,)
        missing = [name for name in expected if name not in state]
        if missing:
            raise ValueError(f"{source} does not fit the {algo} policy of config.json (missing {missing[:3]})")
        for name, shape in expected.items():
            if state[name].shape != shape or state[name].dtype != np.float32:
                raise ValueError(f"{source} tensor {name!r} is {state[name].dtype} {state[name].shape}, the {algo} "
                                 f"policy of config.json needs float32 {shape}")
        layers = [(state[f"{key}.weight"], state[f"{key}.bias"]) for key in keys]
        return cls(layers, arch.activation, squash, observation_space, action_space)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Actions (n, m) for observations (n, d)."""
        h = np.asarray(obs, dtype=float)
        for w, b in self.layers[:-1]:
            h = self.activation(h @ w + b)
        w, b = self.layers[-1]
        y = h @ w + b
        if self.squash:
            return self._low + 0.5 * (np.tanh(y) + 1.0) * (self._high - self._low)
        return np.clip(y, self._low, self._high)

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        """``(actions, None)`` as SB3's ``predict`` returns them; only deterministic actions."""
        if not deterministic:
            raise ValueError("Actor acts deterministically only")
        return self(obs), None
