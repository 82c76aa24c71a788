"""The configuration of one training run, saved as ``config.json`` beside the model."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import gymnasium as gym

import uavgym  # noqa: F401  (registers the env ids)
from uavgym.wrappers.residual import ResidualWrapper

CONFIG_FILE = "config.json"
DEFAULT_BETA = 0.2
"""The residual's authority where neither the command line nor the hyperparameter file gives one."""
MONITOR_SEED_START = 900
"""First of the seeds on which training is monitored (TensorBoard): held out from training and apart from
the evaluation seeds, so the figures a user watches are not the final test."""


@dataclass
class RunConfig:
    """Everything needed to rebuild a run's env, wrapper and algorithm.

    :param env_id: the plain env id, e.g. ``uavgym/QuadrotorAttitude-v0``
    :param algo: ``ppo`` (default), ``sac`` or ``td3``
    :param residual: True: learn a correction on top of ``expert``; False: pure RL on the plain env
    :param expert: the controller the residual corrects, a name of :data:`baselines.EXPERTS` (any registered
        controller of the env, e.g. ``itbssm``; residual runs only)
    :param beta: authority of the residual as a fraction of the input limit (None: ``beta`` of the
        hyperparameter file, or 0.2 where it has none)
    :param action_repeat: control periods per agent step
    :param timesteps: agent steps to train for (None: ``n_timesteps`` of the hyperparameter file)
    :param seed: seed of the algorithm; training copy ``i`` is seeded ``seed + i``
    :param n_envs: parallel training copies (None: ``n_envs`` of the hyperparameter file)
    :param train_scenario: scenario the agent trains on (None: the env's default scenario)
    :param eval_scenario: scenario the final comparison runs on (None: the env's default scenario)
    :param eval_seeds: number of evaluation seeds
    :param eval_seed_start: first evaluation seed; the evaluation seeds must not overlap the training
        seeds ``seed .. seed + n_envs - 1`` nor the monitoring seeds
    :param checkpoint_every: agent steps between checkpoints (model, and replay buffer for SAC/TD3)
    :param monitor_every: agent steps between evaluations on the monitoring seeds, logged to TensorBoard
        (0: none)
    :param monitor_seeds: how many monitoring seeds (from :data:`MONITOR_SEED_START`)
    :param error_scale: reward's tracking-error scale (see :class:`uavgym.rewards.TrackingReward`); None:
        the env's default
    :param error_shape: reward's error cost, ``rational`` or ``exponential``; None: the env's default
    :param hyperparams: overrides of the hyperparameter file (``--hyperparams``); after :meth:`validate`,
        the run's full algorithm hyperparameters
    """

    env_id: str = "uavgym/QuadrotorAttitude-v0"
    algo: str = "ppo"
    residual: bool = True
    expert: str = "paper"
    beta: float | None = None
    action_repeat: int = 1
    timesteps: int | None = None
    seed: int = 0
    n_envs: int | None = None
    train_scenario: str | None = "randomized"
    eval_scenario: str | None = "randomized"
    eval_seeds: int = 10
    eval_seed_start: int = 1000
    checkpoint_every: int = 250_000
    monitor_every: int = 100_000
    monitor_seeds: int = 3
    error_scale: float | list[float] | None = None
    error_shape: str | None = None
    hyperparams: dict[str, Any] = field(default_factory=dict)

    def validate(self) -> None:
        """Raise ValueError naming the first bad field, before anything is built or trained; fill in what
        was left to defaults: the env's default scenario, the budget and hyperparameters of the file."""
        from agents import hyperparameters
        from baselines import controller_names

        if not isinstance(self.env_id, str) or self.env_id not in gym.registry:
            known = sorted(k for k in gym.registry if k.startswith("uavgym/") and "-Residual-" not in k)
            raise ValueError(f"unknown env id {self.env_id!r}; uavgym envs: {', '.join(known)}")
        if "-Residual-" in self.env_id:
            raise ValueError(f"give the plain env id (the residual wrapper is added by residual=True), got {self.env_id!r}")
        if self.algo not in hyperparameters.ALGORITHM_NAMES:
            raise ValueError(f"unknown algorithm {self.algo!r}; choose from {', '.join(hyperparameters.ALGORITHM_NAMES)}")
        if not isinstance(self.residual, bool):
            raise ValueError(f"residual must be true or false, got {self.residual!r}")
        if self.residual and not (isinstance(self.expert, str) and (self.expert in controller_names(self.env_id) or ":" in self.expert)):
            raise ValueError(
                f"unknown expert {self.expert!r} for {self.env_id}; available: {', '.join(controller_names(self.env_id))} "
                "(or a custom controller as module:Class or file.py:Class)"
            )
        if not isinstance(self.hyperparams, dict):
            raise ValueError(f"hyperparams must be a mapping, got {self.hyperparams!r}")
        file_params, _ = hyperparameters.defaults_for(self.algo, self.env_id)
        params = hyperparameters.check(self.algo, hyperparameters.merged(file_params, self.hyperparams), "--hyperparams")
        self.timesteps = params["n_timesteps"] if self.timesteps is None else self.timesteps
        self.n_envs = params["n_envs"] if self.n_envs is None else self.n_envs
        self.beta = params.get("beta", DEFAULT_BETA) if self.beta is None else self.beta
        if not (isinstance(self.beta, (int, float)) and not isinstance(self.beta, bool) and 0 < self.beta <= 1):
            raise ValueError(f"beta must be a number in (0, 1], got {self.beta!r}")
        params.update(n_timesteps=self.timesteps, n_envs=self.n_envs, beta=self.beta)
        self.hyperparams = params
        for name in ("action_repeat", "timesteps", "n_envs", "eval_seeds", "checkpoint_every", "monitor_seeds"):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        for name in ("seed", "eval_seed_start", "monitor_every"):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 0):
                raise ValueError(f"{name} must be an integer >= 0, got {value!r}")
        train = range(self.seed, self.seed + self.n_envs)
        monitor = range(MONITOR_SEED_START, MONITOR_SEED_START + self.monitor_seeds)
        evaluation = range(self.eval_seed_start, self.eval_seed_start + self.eval_seeds)
        for name, other in (("training", train), ("monitoring", monitor)):
            if _overlap(evaluation, other):
                raise ValueError(
                    f"the evaluation seeds {_span(evaluation)} overlap the {name} seeds {_span(other)}: "
                    "choose another --eval-seed-start or --seed"
                )
        if self.monitor_every and _overlap(train, monitor):
            raise ValueError(f"the monitoring seeds {_span(monitor)} overlap the training seeds {_span(train)}: choose another --seed")
        if self.error_scale is not None:
            from uavgym.rewards import TrackingReward

            scale = tuple(self.error_scale) if isinstance(self.error_scale, (list, tuple)) else self.error_scale
            try:
                TrackingReward(error_scale=scale)
            except (TypeError, ValueError):
                raise ValueError(f"error_scale must be a number > 0 or a list of them, got {self.error_scale!r}") from None
        from uavgym.rewards import ERROR_SHAPES

        if self.error_shape is not None and self.error_shape not in ERROR_SHAPES:
            raise ValueError(f"error_shape must be one of {ERROR_SHAPES}, got {self.error_shape!r}")
        self._fill_scenarios()

    def _fill_scenarios(self) -> None:
        """The env's default scenario where none is given; each scenario a name of the env's table or a
        custom one (``module:attribute`` / ``file.py:attribute``) that resolves to the env's scenario class."""
        from uavgym.scenarios import lookup, scenario_table

        table, default = scenario_table(self.env_id)
        self.train_scenario = self.train_scenario or default
        self.eval_scenario = self.eval_scenario or default
        for name in ("train_scenario", "eval_scenario"):
            value = getattr(self, name)
            if not isinstance(value, str):
                raise ValueError(f"{name} must be a scenario name, got {value!r}")
            try:
                lookup(table, value, self.env_id)
            except KeyError as err:
                raise ValueError(f"{name}: {err.args[0]}") from None

    @property
    def eval_seed_range(self) -> range:
        return range(self.eval_seed_start, self.eval_seed_start + self.eval_seeds)

    @property
    def monitor_seed_range(self) -> range:
        return range(MONITOR_SEED_START, MONITOR_SEED_START + self.monitor_seeds)

    @property
    def expert_target(self) -> str:
        """The expert as ``"module:Class"``: its entry in :data:`baselines.EXPERTS`, or the custom one given."""
        from baselines import EXPERTS

        return EXPERTS.get(self.env_id, {}).get(self.expert, self.expert)

    @property
    def label(self) -> str:
        """What the run is, for tables: e.g. ``residual-ppo on paper`` or ``pure-sac``."""
        return f"residual-{self.algo} on {self.expert}" if self.residual else f"pure-{self.algo}"

    def save(self, directory: str | Path) -> Path:
        path = Path(directory) / CONFIG_FILE
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(asdict(self), indent=2) + "\n")
        return path

    @classmethod
    def load(cls, directory: str | Path) -> "RunConfig":
        """The config of a run directory, checked with :meth:`validate` (a ValueError names the bad field)."""
        path = Path(directory) / CONFIG_FILE
        if not path.is_file():
            raise FileNotFoundError(f"no {CONFIG_FILE} in {directory}: not a uavgym training run")
        try:
            data: Any = json.loads(path.read_text())
        except (UnicodeDecodeError, json.JSONDecodeError) as err:
            raise ValueError(f"{path} is not valid JSON ({err}); the run directory is damaged") from None
        if not isinstance(data, dict):
            raise ValueError(f"{path} must hold a JSON object")
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"{path} has unknown fields {sorted(unknown)}")
        config = cls(**data)
        try:
            config.validate()
        except ValueError as err:
            raise ValueError(f"{path}: {err}") from None
        return config


def _overlap(a: range, b: range) -> bool:
    return max(a.start, b.start) < min(a.stop, b.stop)


def _span(r: range) -> str:
    return f"{r.start}-{r.stop - 1}" if len(r) > 1 else str(r.start)


def make_env(config: RunConfig, scenario: str | None = None) -> gym.Env:
    """The env a run trains on: the plain env, wrapped in the residual wrapper for residual runs."""
    env = gym.make(config.env_id, scenario=scenario or config.train_scenario)
    overrides = {k: v for k, v in (("error_scale", config.error_scale), ("error_shape", config.error_shape)) if v is not None}
    if overrides:
        reward = replace(env.unwrapped.default_reward, **overrides)
        env = gym.make(config.env_id, scenario=scenario or config.train_scenario, reward=reward)
    if config.residual:
        env = ResidualWrapper(
            env, expert=config.expert_target, beta=config.beta, action_repeat=config.action_repeat
        )
    return env
