"""What every uavgym env shares: a ``gymnasium.Env`` over its plant's batch of one copy.

Each plant module has a batch class (N copies, batch-first: a :class:`uavgym.envs.batch.PlantBatch`) and an
env that is a :class:`BatchEnv` over that batch built for N = 1; :class:`uavgym.vector.base.PlantVectorEnv` is
the same over N copies.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any, Collection, Mapping

import gymnasium as gym
import numpy as np

from uavgym.control import ControlSpec, Measurement
from uavgym.render import Scene, draw
from uavgym.rewards import TrackingReward
from uavgym.validation import check_action

if TYPE_CHECKING:
    from uavgym.envs.batch import PlantBatch


RENDER_MODES = ["rgb_array"]
"""What every uavgym env renders natively (:mod:`uavgym.render`). ``gym.make(id, render_mode="human")`` gets
gymnasium's HumanRendering window over it (needs pygame), ``"rgb_array_list"`` its RenderCollection."""


def check_reset_options(options: object, known: Collection[str]) -> dict[str, Any]:
    """``options`` of a ``reset`` as a dict, or a ValueError naming what is wrong; nothing is changed.

    The one rule for single and vector envs: ``options`` is None or a dict whose keys the env documents
    (``known``); anything else is refused before the env changes.

    :param options: what the caller passed
    :param known: the option names the env takes
    """
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"reset options must be a dict or None, got {type(options).__name__} {options!r}")
    unknown = [key for key in options if key not in known]
    if unknown:
        takes = ", ".join(repr(k) for k in known) if known else "no options"
        raise ValueError(f"unknown reset option {unknown[0]!r}; this env takes {takes}")
    return dict(options)


def batch_row(batch_info: Mapping[str, np.ndarray], row: int = 0) -> dict[str, Any]:
    """One copy's entries of a batch info dict, copied so later steps cannot change them."""
    return {k: (v[row].item() if v.ndim == 1 else v[row].copy()) for k, v in batch_info.items()}


def with_plant(scenario: Any, params: Any, params_type: type) -> Any:
    """``scenario`` with its plant parameters replaced by ``params`` (a ``params_type``), or ``scenario`` itself
    when ``params`` is None: the env's ``params=`` argument, folded into the scenario the batch runs."""
    if params is None:
        return scenario
    if not isinstance(params, params_type):
        raise TypeError(f"params must be a {params_type.__name__}, got {type(params).__name__}")
    return dataclasses.replace(scenario, plant=params)


class KeptObservation:
    """Mixin for a batch whose ``step`` already builds the observation of the new state: it keeps that
    observation, keyed on the time array it belongs to, so that the env and the vector env do not build it
    again (:meth:`current_observation` is the optional batch method they look for). A batch that changes
    rows of ``t`` in place on reset refreshes those rows of ``_obs_now`` itself.

    A batch with measurement noise sets :attr:`keeps_observation` to False: its step builds the observation
    from the true state, and the observation must come from the noisy measurement instead."""

    _obs_now: np.ndarray | None = None
    _obs_key: np.ndarray | None = None
    t: np.ndarray
    keeps_observation: bool = True

    def _keep_observation(self, obs: np.ndarray) -> None:
        if self.keeps_observation:
            self._obs_now, self._obs_key = obs, self.t

    def current_observation(self, m: Measurement | None = None) -> np.ndarray:
        """``observation(measurement())`` of the current state, (N, n_obs) float32; pass ``m`` if you have it."""
        if self._obs_key is self.t:
            return self._obs_now
        return self.observation(m if m is not None else self.measurement())


class BatchEnv(gym.Env):
    """``reset``/``step`` of a single env over ``self.batch`` (one copy of its :attr:`batch_type`).

    A plant's env sets the class attributes :attr:`batch_type` (its :class:`~uavgym.envs.batch.PlantBatch`)
    and :attr:`headline_metric` (the key of ``episode_metrics`` that comparisons of learned and model-based
    control report first), implements :meth:`_scene` (what a frame shows) and ``episode_metrics``, and calls
    ``BatchEnv.__init__`` with its scenario object (its own ``__init__`` resolves names and folds a ``params``
    argument into the scenario, :func:`with_plant`). Both spaces derive from the batch's control spec; the
    termination reasons and default reward are the batch type's. Actions are checked
    (:func:`uavgym.validation.check_action`) and mapped onto the physical input range by the control
    spec; a step that leaves the state non-finite returns the last finite observation.

    ``reset(options=...)`` takes None or a dict of the keys in :attr:`reset_options` (none for the single
    envs); anything else raises a ValueError before the env changes. ``render_mode="rgb_array"`` makes
    :meth:`render` return the frame of :mod:`uavgym.render`; ``metadata["render_fps"]`` is the control rate,
    so a video plays in real time.

    :param scenario: the plant's scenario object
    :param reward: reward weights (:class:`TrackingReward`); the batch type's ``default_reward`` if None
    :param render_mode: None or ``"rgb_array"``
    """

    metadata = {"render_modes": RENDER_MODES, "render_fps": 100}
    reset_options: Collection[str] = ()
    """The keys ``reset(options=...)`` takes: none for a single env."""
    batch_type: type[PlantBatch]
    termination_reasons: Mapping[int, str]
    """Termination code -> the text of ``info["termination"]``."""
    default_reward: TrackingReward
    """The reward weights when the user gives none (``train.py`` overrides fields of it)."""
    headline_metric: str
    batch: PlantBatch
    scenario: Any
    params: Any
    measurement: Measurement | None = None

    def __init__(self, scenario: Any, reward: TrackingReward | None = None, render_mode: str | None = None) -> None:
        self._check_render_mode(render_mode)
        self._use_batch(self.batch_type(scenario, 1, reward))
        self.scenario = self.batch.scenario
        self.params = self.scenario.plant

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """A plant env's termination reasons and default reward are its batch type's."""
        super().__init_subclass__(**kwargs)
        batch_type = cls.__dict__.get("batch_type")
        if batch_type is not None:
            cls.termination_reasons = batch_type.termination_reasons
            cls.default_reward = batch_type.default_reward

    def _check_render_mode(self, render_mode: str | None) -> None:
        """Keep ``render_mode`` (None or one of :data:`RENDER_MODES`), or a ValueError naming the modes."""
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode {render_mode!r} is not supported; uavgym envs render {RENDER_MODES} (or None)")
        self.render_mode = render_mode

    def _scene(self, truth: Mapping[str, Any], last_input: np.ndarray) -> Scene:
        """What a frame of one copy shows.

        :param truth: the copy's truth (:func:`batch_row` of the batch's ``truth()``)
        :param last_input: the input applied over the last period (physical units)
        """
        raise NotImplementedError

    def frames_of(self, batch: PlantBatch, last_input: np.ndarray) -> tuple[np.ndarray, ...]:
        """The frames of every copy of ``batch`` (this env's batch, or a vector env's over the same scenario),
        each drawn as :meth:`render` draws the single env in that state.

        :param batch: a batch of this env's plant
        :param last_input: the input each copy applied over the last period (N, m), physical units
        """
        truth = batch.truth()
        return tuple(draw(self._scene(batch_row(truth, i), last_input[i])) for i in range(len(last_input)))

    def render(self) -> np.ndarray | None:
        """The current frame, ``(240, 320, 3)`` uint8, with ``render_mode="rgb_array"``; None (and a
        warning, as gymnasium's envs do) without a render mode."""
        if self.render_mode is None:
            gym.logger.warn(f"{type(self).__name__}.render() without a render_mode: make the env with render_mode='rgb_array'")
            return None
        if self.measurement is None:
            raise RuntimeError("call reset() before render()")
        return self.frames_of(self.batch, self.measurement.last_input)[0]

    def _reward(self, reward: TrackingReward | None) -> TrackingReward:
        """``reward``, checked, or the env's :attr:`default_reward` when None (for an env that builds its batch
        itself: the fixed-wing env, until it is ported to :class:`~uavgym.envs.batch.PlantBatch`)."""
        if reward is None:
            return self.default_reward
        if not isinstance(reward, TrackingReward):
            raise TypeError(f"reward must be a TrackingReward, got {type(reward).__name__}")
        return reward

    def _use_batch(self, batch: PlantBatch) -> None:
        """Run on ``batch`` (one copy): the action space is ``[-1, 1]`` per input of its control spec, the
        observation space an unbounded float32 box of the spec's ``observation_size``."""
        self.batch = batch
        spec: ControlSpec = batch.spec
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(spec.num_inputs,), dtype=np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(spec.observation_size,), dtype=np.float32)
        self.metadata = dict(type(self).metadata, render_fps=round(1.0 / spec.dt))

    @property
    def control_spec(self) -> ControlSpec:
        """Sample time, input limits and the nominal model, for building controllers."""
        return self.batch.spec

    def _observe(self, m: Measurement) -> np.ndarray:
        current = getattr(self.batch, "current_observation", None)
        return (current(m) if current is not None else self.batch.observation(m))[0]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode (``seed`` as gymnasium's); ``options`` as the class docstring says."""
        check_reset_options(options, self.reset_options)
        super().reset(seed=seed)
        self.batch.reset([self.np_random], [0])
        self.measurement = self.batch.measurement()
        return self.batch.observation(self.measurement)[0], batch_row(self.batch.truth())

    def step(self, action):
        if self.measurement is None:
            raise RuntimeError("call reset() before step()")
        a = check_action(action, self.action_space.shape)
        command = self.batch.spec.denormalize(a)[None, :]
        previous = self.measurement
        reward, code, truncated, info = self.batch.step(command)
        info = batch_row(info)
        terminated = bool(code[0] > 0)
        if terminated:
            info["termination"] = self.termination_reasons[int(code[0])]
        self.measurement = self.batch.measurement()
        obs = self._observe(self.measurement)
        if not np.isfinite(obs).all():
            obs = self.batch.observation(previous)[0]  # the last finite observation
        return obs, float(reward[0]), terminated, bool(truncated[0]), info
