"""A trained run loaded back as a :class:`uavgym.control.Controller`, acting in numpy (no torch).

Loading runs no code from the run directory: the actor is rebuilt from the validated ``config.json`` and
only parameter arrays are read from ``model.zip`` (:func:`agents.actor.read_state`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from agents.actor import POLICY_WEIGHTS, Actor, architecture, read_state
from agents.config import RunConfig, make_env
from uavgym.control import ControllerFactory, ControlSpec, Measurement
from uavgym.wrappers.residual import residual_input, with_expert_input

MODEL_FILE = "model.zip"


class TrainedController:
    """Runs a trained policy (and, for residual runs, its expert) from measurements alone.

    It rebuilds the observation the policy was trained on with the env's ``spec.observe``, appends the
    expert's normalised command for residual runs, and returns ``u_expert + beta * a * u_max`` (residual) or
    the denormalised action (pure RL). The policy acts every ``action_repeat`` periods and its action is
    held in between, as in training. Deterministic actions.

    :param model: the policy: an :class:`~agents.actor.Actor` (:func:`load_actor`), an SB3 policy or model,
        or anything with its ``observation_space``, ``action_space`` and ``predict(obs, deterministic=True)``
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


def actor_of(config: RunConfig, state: dict[str, np.ndarray], source: str) -> Actor:
    """The :class:`~agents.actor.Actor` of a validated run's config and parameter arrays, with the spaces of
    the env the run trained in (:func:`agents.config.make_env`).

    :param config: the run's validated configuration
    :param state: its parameter arrays (from ``model.zip``, or the state dict of a policy being trained)
    :param source: what to call the weights in messages
    """
    env = make_env(config)
    try:
        observation_space, action_space = env.observation_space, env.action_space
    finally:
        env.close()
    arch = architecture(config.hyperparams.get("policy_kwargs") or {}, config.algo)
    return Actor.from_state(state, config.algo, arch, observation_space, action_space, source)


def run_files(run_dir: str | Path) -> tuple[RunConfig, Path]:
    """A run directory's validated config and the path of its ``model.zip`` (nothing read from the model yet).

    :param run_dir: the run directory
    :raises FileNotFoundError: no ``config.json`` or ``model.zip``
    :raises ValueError: an invalid config
    """
    run_dir = Path(run_dir)
    config = RunConfig.load(run_dir)
    config.validate()
    path = run_dir / MODEL_FILE
    if not path.is_file():
        raise FileNotFoundError(f"no {MODEL_FILE} in {run_dir}")
    return config, path


def load_actor(run_dir: str | Path) -> tuple[Actor, RunConfig]:
    """The actor of a run directory and its config, loaded without unpickling anything from it.

    :param run_dir: the run directory
    :raises FileNotFoundError: no ``config.json`` or ``model.zip``
    :raises ValueError: an invalid config, or weights that are not this policy's actor
    """
    config, path = run_files(run_dir)
    return actor_of(config, read_state(path), f"{path}: {POLICY_WEIGHTS}"), config


def controller_factory(run_dir: str | Path) -> ControllerFactory:
    """A ``(spec, num_envs) -> TrainedController`` factory for the run in ``run_dir`` (actor loaded once,
    with :func:`load_actor`: nothing from the directory is unpickled, torch is not imported).

    :param run_dir: the run directory
    """
    actor, config = load_actor(run_dir)

    def factory(spec: ControlSpec, num_envs: int = 1) -> TrainedController:
        return TrainedController(actor, config, spec, num_envs)

    return factory


def load(run_dir: str | Path, spec: ControlSpec, num_envs: int = 1) -> TrainedController:
    """Load the run in ``run_dir`` as a controller for an env with control spec ``spec`` (with
    :func:`load_actor`: nothing from the directory is unpickled).

    Raises ValueError if the policy's observation/action spaces do not match that env.

    :param run_dir: the run directory
    :param spec: the control spec of the env the controller runs in
    :param num_envs: number of copies
    """
    return controller_factory(run_dir)(spec, num_envs)
