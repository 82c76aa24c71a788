"""A trained stable-baselines3 policy loaded back as a :class:`uavgym.control.Controller`.

Loading runs no code from the run directory: the policy is rebuilt from the validated ``config.json``
and only parameter tensors are read from ``model.zip`` (:func:`load_policy`).
"""

from __future__ import annotations

import io
import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.policies import BasePolicy

from agents.algorithms import ALGORITHMS, policy_kwargs_for
from agents.hyperparameters import activation_classes
from agents.config import CONFIG_FILE, RunConfig
from uavgym.control import ControllerFactory, ControlSpec, Measurement
from uavgym.wrappers.residual import residual_input, with_expert_input

MODEL_FILE = "model.zip"
POLICY_WEIGHTS = "policy.pth"
"""The entry of ``model.zip`` that holds the policy's parameters (SB3 writes it with ``torch.save``)."""

_NET_ARCH_HEADS = {"sac": {"pi", "qf"}, "td3": {"pi", "qf"}, "ppo": {"pi", "vf"}}
"""The keys of a dict ``net_arch``: actor and critic(s) of each algorithm."""

ACTIVATIONS: dict[str, type[torch.nn.Module]] = activation_classes()
"""The activations a loaded policy may name (``policy_kwargs.activation_fn``: the name, or the class)."""


class TrainedController:
    """Runs a trained policy (and, for residual runs, its expert) from measurements alone.

    It rebuilds the observation the policy was trained on with the env's ``spec.observe``, appends the
    expert's normalised command for residual runs, and returns ``u_expert + beta * a * u_max`` (residual) or
    the denormalised action (pure RL). The policy acts every ``action_repeat`` periods and its action is
    held in between, as in training. Deterministic actions.

    :param model: the policy: an SB3 policy (:func:`load_policy`) or model, or anything with its
        ``observation_space``, ``action_space`` and ``predict(obs, deterministic=True)``
    :param config: the run's configuration
    :param spec: the control spec of the env it runs in; spaces must match the model's
    :param num_envs: number of copies
    """

    def __init__(self, model: Any, config: RunConfig, spec: ControlSpec, num_envs: int = 1) -> None:
        from uavgym.control import resolve

        self.model, self.config, self.spec, self.num_envs = model, config, spec, num_envs
        m = spec.num_inputs
        expected_obs = spec.observation_size + (m if config.residual else 0)
        obs_shape = tuple(model.observation_space.shape)
        act_shape = tuple(model.action_space.shape)
        if obs_shape != (expected_obs,) or act_shape != (m,):
            raise ValueError(
                f"the model's spaces (observation {obs_shape}, action {act_shape}) do not match this env "
                f"(observation ({expected_obs},), action ({m},)); it was trained on {config.env_id} "
                f"({'residual' if config.residual else 'pure'} RL)"
            )
        if spec.observe is None:
            raise ValueError("the env's control spec has no observe function; cannot rebuild observations")
        self.expert = resolve(config.expert_target)(spec, num_envs) if config.residual else None
        self.u_max = np.asarray(spec.input_high, dtype=float)
        self._action = np.zeros((num_envs, m))
        self._count = np.zeros(num_envs, dtype=np.int64)

    def __getattr__(self, name: str) -> Any:
        # Forward observer read-outs (``disturbance_estimate``) of the expert, so metrics that need them
        # work for residual policies too.
        if name == "disturbance_estimate" and self.__dict__.get("expert") is not None:
            return getattr(self.expert, name)
        raise AttributeError(name)

    def reset(self, seed: int | None = None, mask: np.ndarray | None = None) -> None:
        rows = np.ones(self.num_envs, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        self._count[rows] = 0
        if self.expert is not None:
            self.expert.reset(seed=seed, mask=mask)

    def act(self, m: Measurement) -> np.ndarray:
        self._count[m.first] = 0
        obs = self.spec.observe(m)
        if self.expert is not None:
            u_expert = np.asarray(self.expert.act(m), dtype=float)
            obs = with_expert_input(self.spec, obs, u_expert)
        due = self._count % self.config.action_repeat == 0
        if np.any(due):
            action, _ = self.model.predict(obs[due], deterministic=True)
            self._action[due] = np.clip(action, -1.0, 1.0)
        self._count += 1
        if self.expert is None:
            return self.spec.denormalize(self._action.copy())
        return u_expert + residual_input(self.config.beta, self._action, self.u_max)


def load_model(run_dir: str | Path) -> tuple[Any, RunConfig]:
    """The full SB3 model and config of a run directory (``model.zip`` + ``config.json``), for inspecting
    a run you trust (step count, hyperparameters): SB3's ``load`` unpickles ``model.zip``'s serialized
    entries, which runs any code they name. Controllers are built with :func:`load_policy` instead.

    :param run_dir: the run directory
    """
    run_dir = Path(run_dir)
    config = RunConfig.load(run_dir)
    path = run_dir / MODEL_FILE
    if not path.is_file():
        raise FileNotFoundError(f"no {MODEL_FILE} in {run_dir}")
    model = ALGORITHMS[config.algo].load(path, device="cpu")
    return model, config


def _net_arch(value: Any, algo: str) -> list[int] | dict[str, list[int]]:
    def layers(sizes: Any, field: str) -> list[int]:
        if not (isinstance(sizes, list) and all(type(n) is int and n >= 1 for n in sizes)):
            raise ValueError(f"{field} must be a list of positive integers, got {sizes!r}")
        return list(sizes)

    if not isinstance(value, dict):
        return layers(value, "policy_kwargs.net_arch")
    heads = _NET_ARCH_HEADS[algo]
    unknown = sorted(set(value) - heads, key=str)
    if unknown:
        raise ValueError(
            f"policy_kwargs.net_arch has unknown head {unknown[0]!r} for {algo}; heads: {', '.join(sorted(heads))}"
        )
    return {head: layers(sizes, f"policy_kwargs.net_arch[{head!r}]") for head, sizes in value.items()}


def policy_architecture(given: Any, algo: str) -> dict[str, Any]:
    """The validated keyword arguments of an SB3 policy, from a run's ``policy_kwargs``
    (:func:`agents.algorithms.policy_kwargs_for`).

    ``net_arch`` (a list of positive layer sizes, or a dict of such lists per head) and ``activation_fn``
    (a name or class of :data:`ACTIVATIONS`) shape the network. ``log_std_init`` (a finite number) and
    ``ortho_init`` (a bool) only set initial values, which the loaded tensors replace: checked, then left
    out. ``use_sde`` is accepted only as False (the value SB3 writes into the dict). Anything else raises
    ValueError naming the field.

    :param given: the run's ``policy_kwargs``
    :param algo: the run's algorithm
    """
    if not isinstance(given, dict):
        raise ValueError(f"policy_kwargs must be a mapping, got {given!r}")
    kwargs: dict[str, Any] = {}
    for key, value in given.items():
        if key == "net_arch":
            kwargs[key] = _net_arch(value, algo)
        elif key == "activation_fn":
            activation = ACTIVATIONS.get(value) if isinstance(value, str) else value
            if activation not in ACTIVATIONS.values():
                raise ValueError(f"policy_kwargs.activation_fn must be one of {', '.join(ACTIVATIONS)}, got {value!r}")
            kwargs[key] = activation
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
    return kwargs


def _no_optimizer(params: Any, lr: float, **kwargs: Any) -> None:
    """The optimizer of a policy built for acting: none. (Building torch's Adam imports torch's compiler stack,
    about 1.5 s, which an evaluation never uses.)"""
    return None


def build_policy(config: RunConfig) -> BasePolicy:
    """A fresh SB3 ``MlpPolicy`` of the run's algorithm and architecture, with the spaces of the env the run
    trained in (:func:`agents.training.make_env`), in evaluation mode on the CPU, without an optimizer (it only acts).

    :param config: the run's validated configuration
    """
    from agents.training import make_env

    env = make_env(config)
    try:
        observation_space, action_space = env.observation_space, env.action_space
    finally:
        env.close()
    policy_class = ALGORITHMS[config.algo].policy_aliases["MlpPolicy"]
    kwargs = policy_architecture(policy_kwargs_for(config), config.algo)
    policy = policy_class(observation_space, action_space, lambda _: 0.0, **{**kwargs, "optimizer_class": _no_optimizer})
    policy.set_training_mode(False)
    return policy.to("cpu")


_TORCH_ADVICE = ("Weights only load failed", "Please file an issue", "Check the documentation")
"""The lines of torch's refusal that advise rather than say what the file holds (left out of our message)."""


def read_weights(path: Path) -> dict[str, torch.Tensor]:
    """The parameter tensors of a ``model.zip``: its ``policy.pth`` entry, read with
    ``torch.load(weights_only=True)``, which builds tensors and containers only and refuses anything else.
    No other entry is read.

    :param path: the ``model.zip``
    """
    try:
        with zipfile.ZipFile(path) as archive:
            raw = archive.read(POLICY_WEIGHTS)
    except zipfile.BadZipFile as err:
        raise ValueError(f"{path} is not a zip archive: {err}") from None
    except KeyError:
        raise ValueError(f"{path} has no {POLICY_WEIGHTS}") from None
    try:
        state = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises several types for a foreign or damaged file; all are refusals
        lines = (line.strip() for line in str(err).splitlines())
        reason = "; ".join(line for line in lines if line and not line.startswith(_TORCH_ADVICE)) or type(err).__name__
        raise ValueError(f"{path}: {POLICY_WEIGHTS} cannot be loaded as tensors only ({reason})") from None
    if not isinstance(state, dict) or not all(
        isinstance(k, str) and isinstance(v, torch.Tensor) and v.layout == torch.strided for k, v in state.items()
    ):
        raise ValueError(f"{path}: {POLICY_WEIGHTS} is not a dict of parameter names to dense tensors")
    return state


def load_policy(run_dir: str | Path) -> tuple[BasePolicy, RunConfig]:
    """The policy of a run directory, loaded without unpickling anything from it.

    The policy is rebuilt from the validated ``config.json`` (:func:`build_policy`) and only its parameter
    tensors are read from ``model.zip`` (:func:`read_weights`); the SB3 entries of the archive that hold
    pickles (``data``'s serialized objects, optimizer states) are never read. It acts as SB3's ``load`` of
    the same file does.

    :param run_dir: the run directory
    :raises FileNotFoundError: no ``config.json`` or ``model.zip``
    :raises ValueError: an invalid config, or weights that are not this policy's tensors
    """
    run_dir = Path(run_dir)
    config = RunConfig.load(run_dir)
    config.validate()
    path = run_dir / MODEL_FILE
    if not path.is_file():
        raise FileNotFoundError(f"no {MODEL_FILE} in {run_dir}")
    policy = build_policy(config)
    state = read_weights(path)
    expected = {name: (tuple(t.shape), t.dtype) for name, t in policy.state_dict().items()}
    missing, unexpected = sorted(set(expected) - set(state)), sorted(set(state) - set(expected))
    if missing or unexpected:
        raise ValueError(
            f"{path}: {POLICY_WEIGHTS} does not fit the {config.algo} policy of {CONFIG_FILE} "
            f"(missing {missing[:3]}, unexpected {unexpected[:3]})"
        )
    for name, tensor in state.items():
        if (tuple(tensor.shape), tensor.dtype) != expected[name]:
            raise ValueError(
                f"{path}: {POLICY_WEIGHTS} tensor {name!r} is {tensor.dtype} {tuple(tensor.shape)}, the "
                f"{config.algo} policy of {CONFIG_FILE} needs {expected[name][1]} {expected[name][0]}"
            )
    policy.load_state_dict(state)
    return policy, config


def controller_factory(run_dir: str | Path) -> ControllerFactory:
    """A ``(spec, num_envs) -> TrainedController`` factory for the run in ``run_dir`` (policy loaded once,
    with :func:`load_policy`: nothing from the directory is unpickled).

    :param run_dir: the run directory
    """
    policy, config = load_policy(run_dir)

    def factory(spec: ControlSpec, num_envs: int = 1) -> TrainedController:
        return TrainedController(policy, config, spec, num_envs)

    return factory


def load(run_dir: str | Path, spec: ControlSpec, num_envs: int = 1) -> TrainedController:
    """Load the run in ``run_dir`` as a controller for an env with control spec ``spec`` (with
    :func:`load_policy`: nothing from the directory is unpickled).

    Raises ValueError if the policy's observation/action spaces do not match that env.

    :param run_dir: the run directory
    :param spec: the control spec of the env the controller runs in
    :param num_envs: number of copies
    """
    return controller_factory(run_dir)(spec, num_envs)
