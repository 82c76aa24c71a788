"""The configuration of one training run, saved as ``config.json`` beside the model."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import gymnasium as gym

import uavgym  # noqa: F401  (registers the env ids)

CONFIG_FILE = "config.json"


@dataclass
class RunConfig:
    """Everything needed to rebuild a run's env, wrapper and algorithm.

    :param env_id: the plain env id, e.g. ``uavgym/QuadrotorAttitude-v0``
    :param algo: ``sac`` (default), ``td3`` or ``ppo``
    :param residual: True: learn a correction on top of ``expert``; False: pure RL on the plain env
    :param expert: the expert's name in :data:`baselines.EXPERTS` (residual runs only)
    :param beta: authority of the residual as a fraction of the input limit
    :param action_repeat: control periods per agent step
    :param timesteps: agent steps to train for
    :param seed: seed of the algorithm and of the training envs
    :param n_envs: parallel training envs
    :param train_scenario: scenario the agent trains on (None: the env's default scenario)
    :param eval_scenario: scenario the final comparison runs on (None: the env's default scenario)
    :param eval_seeds: number of evaluation seeds
    :param eval_seed_start: first evaluation seed (held out: training episodes draw from ``seed``'s stream)
    :param checkpoint_every: agent steps between checkpoints (model, and replay buffer for SAC/TD3)
    :param error_scale: reward's tracking-error scale (see :class:`uavgym.rewards.TrackingReward`); None:
        the env's default
    :param error_shape: reward's error cost, ``quadratic`` or ``log``; None: the env's default
    """

    env_id: str = "uavgym/QuadrotorAttitude-v0"
    algo: str = "sac"
    residual: bool = True
    expert: str = "paper"
    beta: float = 0.2
    action_repeat: int = 1
    timesteps: int = 30_000
    seed: int = 0
    n_envs: int = 1
    train_scenario: str | None = None
    eval_scenario: str | None = None
    eval_seeds: int = 5
    eval_seed_start: int = 1000
    checkpoint_every: int = 10_000
    error_scale: float | None = None
    error_shape: str | None = None

    def validate(self) -> None:
        """Raise ValueError naming the first bad field, before anything is built or trained; fill in the
        env's default scenario where none is given."""
        from agents.algorithms import ALGORITHMS
        from baselines import controller_names

        if self.env_id not in gym.registry:
            known = sorted(k for k in gym.registry if k.startswith("uavgym/") and "-Residual-" not in k)
            raise ValueError(f"unknown env id {self.env_id!r}; uavgym envs: {', '.join(known)}")
        if "-Residual-" in self.env_id:
            raise ValueError(f"give the plain env id (the residual wrapper is added by residual=True), got {self.env_id!r}")
        if self.algo not in ALGORITHMS:
            raise ValueError(f"unknown algorithm {self.algo!r}; choose from {', '.join(ALGORITHMS)}")
        if self.residual and self.expert not in controller_names(self.env_id):
            raise ValueError(
                f"unknown expert {self.expert!r} for {self.env_id}; available: {', '.join(controller_names(self.env_id))}"
            )
        if not 0 < self.beta <= 1:
            raise ValueError(f"beta must be in (0, 1], got {self.beta!r}")
        for name in ("action_repeat", "timesteps", "n_envs", "eval_seeds", "checkpoint_every"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if self.error_scale is not None and not self.error_scale > 0:
            raise ValueError(f"error_scale must be > 0, got {self.error_scale!r}")
        from uavgym.rewards import ERROR_SHAPES

        if self.error_shape is not None and self.error_shape not in ERROR_SHAPES:
            raise ValueError(f"error_shape must be one of {ERROR_SHAPES}, got {self.error_shape!r}")
        spec = gym.spec(self.env_id)
        module_name = spec.entry_point.split(":")[0] if isinstance(spec.entry_point, str) else None
        if module_name is not None:
            import importlib
            import inspect

            env_class = gym.envs.registration.load_env_creator(spec.entry_point)
            default = inspect.signature(env_class).parameters["scenario"].default
            self.train_scenario = self.train_scenario or default
            self.eval_scenario = self.eval_scenario or default
            scenarios = importlib.import_module(module_name.replace(".envs.", ".scenarios.")).SCENARIOS
            for name in ("train_scenario", "eval_scenario"):
                if getattr(self, name) not in scenarios:
                    raise ValueError(
                        f"unknown {name} {getattr(self, name)!r} for {self.env_id}; available: {', '.join(scenarios)}"
                    )

    def save(self, directory: str | Path) -> Path:
        path = Path(directory) / CONFIG_FILE
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(asdict(self), indent=2) + "\n")
        return path

    @classmethod
    def load(cls, directory: str | Path) -> "RunConfig":
        path = Path(directory) / CONFIG_FILE
        if not path.is_file():
            raise FileNotFoundError(f"no {CONFIG_FILE} in {directory}: not a uavgym training run")
        data: dict[str, Any] = json.loads(path.read_text())
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"{path} has unknown fields {sorted(unknown)}")
        return cls(**data)
