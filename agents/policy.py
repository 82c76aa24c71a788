"""A trained run as a stable-baselines3 policy, for inspecting it and for tests: rebuilt from the validated
``config.json``, with only the parameter tensors of ``model.zip`` read in (:func:`load_policy`), so no code
from the run directory runs. Controllers act through :mod:`agents.controller` (numpy, no torch) instead.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from stable_baselines3.common.policies import BasePolicy

from agents.actor import POLICY_WEIGHTS, architecture, read_state
from agents.algorithms import ALGORITHMS, policy_kwargs_for
from agents.config import CONFIG_FILE, RunConfig, make_env
from agents.controller import run_files
from agents.hyperparameters import activation_classes

ACTIVATIONS: dict[str, type[torch.nn.Module]] = activation_classes()
"""The activations a loaded policy may name (``policy_kwargs.activation_fn``: the name, or the class)."""


def load_model(run_dir: str | Path) -> tuple[Any, RunConfig]:
    """The full SB3 model and config of a run directory (``model.zip`` + ``config.json``), for inspecting
    a run you trust (step count, hyperparameters): SB3's ``load`` unpickles ``model.zip``'s serialized
    entries, which runs any code they name. Controllers are built with :func:`agents.controller.load_actor` instead.

    :param run_dir: the run directory
    """
    config, path = run_files(run_dir)
    model = ALGORITHMS[config.algo].load(path, device="cpu")
    return model, config


def policy_architecture(given: Any, algo: str) -> dict[str, Any]:
    """The validated keyword arguments of an SB3 policy, from a run's ``policy_kwargs``
    (:func:`agents.algorithms.policy_kwargs_for`), checked by :func:`agents.actor.architecture`.

    ``net_arch`` (a list of positive layer sizes, or a dict of such lists per head) and ``activation_fn``
    (a name or class of :data:`ACTIVATIONS`) shape the network. ``log_std_init`` (a finite number) and
    ``ortho_init`` (a bool) only set initial values, which the loaded tensors replace: checked, then left
    out. ``use_sde`` is accepted only as False (the value SB3 writes into the dict). Anything else raises
    ValueError naming the field.

    :param given: the run's ``policy_kwargs``
    :param algo: the run's algorithm
    """
    if isinstance(given, dict) and "activation_fn" in given:
        names = {cls: name for name, cls in ACTIVATIONS.items()}
        value = given["activation_fn"]
        given = dict(given, activation_fn=names.get(value, value) if isinstance(value, type) else value)
    arch = architecture(given, algo)
    kwargs: dict[str, Any] = {} if arch.net_arch is None else {"net_arch": arch.net_arch}
    if isinstance(given, dict) and "activation_fn" in given:
        kwargs["activation_fn"] = ACTIVATIONS[arch.activation]
    return kwargs


def _no_optimizer(params: Any, lr: float, **kwargs: Any) -> None:
    """The optimizer of a policy built for acting: none. (Building torch's Adam imports torch's compiler stack,
    about 1.5 s, which an evaluation never uses.)"""
    return None


def build_policy(config: RunConfig) -> BasePolicy:
    """A fresh SB3 ``MlpPolicy`` of the run's algorithm and architecture, with the spaces of the env the run
    trained in (:func:`agents.config.make_env`), in evaluation mode on the CPU, without an optimizer (it only acts).

    :param config: the run's validated configuration
    """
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


def read_weights(path: Path) -> dict[str, torch.Tensor]:
    """The parameter tensors of a ``model.zip`` (:func:`agents.actor.read_state`, which builds dense tensors
    and containers only and refuses anything else), as torch tensors.

    :param path: the ``model.zip``
    """
    return {name: torch.from_numpy(array) for name, array in read_state(path).items()}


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
    config, path = run_files(run_dir)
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
