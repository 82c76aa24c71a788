"""A trained stable-baselines3 model loaded back as a :class:`uavgym.control.Controller`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from agents.algorithms import ALGORITHMS
from agents.config import RunConfig
from uavgym.control import ControllerFactory, ControlSpec, Measurement
from uavgym.wrappers.residual import residual_input, with_expert_input

MODEL_FILE = "model.zip"


class TrainedController:
    """Runs a trained policy (and, for residual runs, its expert) from measurements alone.

    It rebuilds the observation the policy was trained on with the env's ``spec.observe``, appends the
    expert's normalised command for residual runs, and returns ``u_expert + beta * a * u_max`` (residual) or
    the denormalised action (pure RL). The policy acts every ``action_repeat`` periods and its action is
    held in between, as in training. Deterministic actions.

    :param model: a loaded SB3 model
    :param config: the run's configuration
    :param spec: the control spec of the env it runs in; spaces must match the model's
    :param num_envs: number of copies
    """

    def __init__(self, model: Any, config: RunConfig, spec: ControlSpec, num_envs: int = 1) -> None:
        from baselines import make_controller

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
        self.expert = make_controller(config.env_id, config.expert, spec, num_envs) if config.residual else None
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
    """The SB3 model and config of a run directory (``model.zip`` + ``config.json``)."""
    run_dir = Path(run_dir)
    config = RunConfig.load(run_dir)
    path = run_dir / MODEL_FILE
    if not path.is_file():
        raise FileNotFoundError(f"no {MODEL_FILE} in {run_dir}")
    model = ALGORITHMS[config.algo].load(path, device="cpu")
    return model, config


def controller_factory(run_dir: str | Path) -> ControllerFactory:
    """A ``(spec, num_envs) -> TrainedController`` factory for the run in ``run_dir`` (model loaded once)."""
    model, config = load_model(run_dir)

    def factory(spec: ControlSpec, num_envs: int = 1) -> TrainedController:
        return TrainedController(model, config, spec, num_envs)

    return factory


def load(run_dir: str | Path, spec: ControlSpec, num_envs: int = 1) -> TrainedController:
    """Load the run in ``run_dir`` as a controller for an env with control spec ``spec``.

    Raises ValueError if the model's observation/action spaces do not match that env.
    """
    return controller_factory(run_dir)(spec, num_envs)
