"""The generic native vector env: N copies of a uavgym env stepped as one batch.

A uavgym env is a thin ``gymnasium.Env`` over a *batch*, the batch-first core of its plant
(:class:`uavgym.envs.batch.PlantBatch`) built for one copy. :class:`BatchVectorEnv` is the same env over the
same batch built for N copies, so one numpy (or compiled) call advances all N; :class:`PlantVectorEnv` builds
it for any plant from the plant's single env, and :mod:`uavgym.vector.plant` is the one ``vector_entry_point``
every plain id registers (its residual id gets :func:`uavgym.vector.residual.make_residual_vector_env`).

What a batch must offer (:class:`~uavgym.envs.batch.PlantBatch` offers it):

- ``num_envs``; ``spec`` (:class:`uavgym.control.ControlSpec`: ``denormalize`` maps actions in [-1, 1] to
  physical inputs);
- ``reset(rngs, rows)``: new episodes in copies ``rows``, copy ``rows[j]`` drawing from ``rngs[j]``;
- ``step(command) -> (reward, code, truncated, info)`` (a :class:`~uavgym.envs.batch.BatchStep`): one
  control period of every copy for physical inputs (N, m); ``code`` (N,) is 0 while running, else a key of
  the env's termination reasons; ``info`` a dict of fresh (N, ...) arrays (the caller may keep and change them);
- ``measurement()``, ``observation(measurement)``, ``truth()`` (the reset info; ``truth(rows)`` if it
  can compute it for some copies only); optionally ``current_observation()``, the observation of the
  current state if the batch already has it.
"""

from __future__ import annotations

import inspect
from functools import lru_cache
from typing import Any, Mapping, Sequence

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from uavgym.control import ControlSpec, Measurement
from uavgym.envs.base import RENDER_MODES, check_reset_options
from uavgym.validation import check_action

MODES = {mode.value: mode for mode in AutoresetMode}


def autoreset_mode_of(mode: str | AutoresetMode) -> AutoresetMode:
    """``mode`` as an :class:`AutoresetMode`, or a ValueError listing the modes."""
    if isinstance(mode, AutoresetMode):
        return mode
    if isinstance(mode, str) and mode in MODES:
        return MODES[mode]
    raise ValueError(f"autoreset_mode must be one of {sorted(MODES)} (or an AutoresetMode), got {mode!r}")


class BatchVectorEnv(VectorEnv):
    """N copies of a uavgym env as one batch; copy ``i`` behaves exactly like the single env.

    ## Equivalence with the single env
    Copy ``i`` of ``reset(seed=s)`` is the single env after ``reset(seed=s + i)``, bit for bit, and it
    stays so through every step and every automatic reset (each copy owns its generator, created like
    ``gymnasium.Env.reset(seed=...)`` does, with ``gymnasium.utils.seeding.np_random``; an automatic reset
    draws from it like the single env's ``reset()`` without a seed). Actions are checked and mapped like
    the single env's; observations, rewards, terminations and truncations are the single env's stacked;
    ``infos`` holds every single-env info key as an (N, ...) array with gymnasium's ``_key`` mask
    (``termination`` is an object array, set where a copy terminated).

    ## Autoreset (``autoreset_mode``, also in ``metadata["autoreset_mode"]``)
    - ``NextStep`` (the default, gymnasium's default): a copy that ends at step t returns its last
      observation at t; the next ``step`` resets it instead of stepping it (its action is ignored) and
      returns its first observation with reward 0, ``terminated = truncated = False`` and its reset info
      (the truth keys only: the step-only keys are masked out for it).
    - ``SameStep``: a copy that ends is reset within the same ``step``; the returned observation is the
      new episode's first, ``infos["final_obs"]`` / ``infos["final_info"]`` (with their ``_`` masks) hold
      the ended episode's last observation and info, and the top-level info of that copy is its reset
      info. This is what stable-baselines3 needs (:mod:`uavgym.vector.sb3`).
    - ``Disabled``: no automatic reset; reset ended copies with ``reset(options={"reset_mask": mask})``
      before stepping again.

    ## Reset options and rendering
    ``reset(options=...)`` takes None or a dict with the keys of :attr:`reset_options` (``reset_mask``: a
    bool array (N,), the copies to reset; default all); anything else raises a ValueError naming the key
    before the env changes (the single envs' rule, :func:`uavgym.envs.base.check_reset_options`). With
    ``render_mode="rgb_array"`` (passed on to the single env), :meth:`render` returns one frame per copy,
    each what the single env in that state draws.

    Internally every copy is stepped every call (a copy that waits for its reset is stepped too and its
    results are discarded); the batch costs the same whatever the copies do.

    :param batch: the batch of ``num_envs`` copies (see the module docstring)
    :param single_observation_space: the single env's observation space
    :param single_action_space: the single env's action space (a Box in [-1, 1])
    :param termination_reasons: termination code -> reason, as the single env puts in ``info["termination"]``
    :param autoreset_mode: ``"NextStep"``, ``"SameStep"`` or ``"Disabled"`` (or an :class:`AutoresetMode`)
    :param max_episode_steps: optional extra truncation after this many steps of an episode (the envs
        truncate themselves at their scenario's duration; ``gym.make_vec`` passes the registered value)
    :param render_env: the single env that draws the copies (its ``render_mode`` and ``render_fps`` are
        this env's), or None for no rendering
    """

    metadata: dict[str, Any] = {"render_modes": RENDER_MODES, "autoreset_mode": AutoresetMode.NEXT_STEP}
    reset_options: tuple[str, ...] = ("reset_mask",)
    """The keys ``reset(options=...)`` takes."""

    def __init__(
        self,
        batch: Any,
        single_observation_space: gym.spaces.Box,
        single_action_space: gym.spaces.Box,
        termination_reasons: Mapping[int, str],
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        render_env: Any | None = None,
    ) -> None:
        if max_episode_steps is not None and not (isinstance(max_episode_steps, (int, np.integer)) and max_episode_steps >= 1):
            raise ValueError(f"max_episode_steps must be an integer >= 1 or None, got {max_episode_steps!r}")
        self.batch = batch
        self.num_envs = int(batch.num_envs)
        self.autoreset_mode = autoreset_mode_of(autoreset_mode)
        self.render_env = render_env
        self.render_mode = None if render_env is None else render_env.render_mode
        self.metadata = dict(type(self).metadata, autoreset_mode=self.autoreset_mode)
        if render_env is not None:
            self.metadata["render_fps"] = render_env.metadata["render_fps"]
        self.single_observation_space = single_observation_space
        self.single_action_space = single_action_space
        self.observation_space = batch_space(single_observation_space, self.num_envs)
        self.action_space = batch_space(single_action_space, self.num_envs)
        self.termination_reasons = dict(termination_reasons)
        self._reason_table = np.full(max(self.termination_reasons, default=0) + 1, None, dtype=object)
        for code, reason in self.termination_reasons.items():
            self._reason_table[code] = reason
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._seeds: list[int | None] = [None] * self.num_envs
        self._ended = np.zeros(self.num_envs, dtype=bool)  # copies whose episode ended and are not reset yet
        self._episode_steps = np.zeros(self.num_envs, dtype=np.int64)
        self._measurement: Measurement | None = None
        self._inner_obs: np.ndarray | None = None  # the batch's observation returned last (per copy)
        self._started = False
        self._truth_takes_rows = "rows" in inspect.signature(batch.truth).parameters

    # ------------------------------------------------------------------ properties

    @property
    def control_spec(self) -> ControlSpec:
        """The single env's control spec (sample time, input limits, nominal model)."""
        return self.batch.spec

    @property
    def measurement(self) -> Measurement:
        """What the vehicles measure now (:class:`uavgym.control.Measurement` of all copies), for controllers."""
        if self._measurement is None:
            if not self._started:
                raise RuntimeError("call reset() first")
            self._measurement = self.batch.measurement()
        return self._measurement

    @property
    def np_random(self) -> tuple[np.random.Generator, ...]:
        """Each copy's generator (as :class:`gymnasium.vector.SyncVectorEnv` gives its envs')."""
        return tuple(self._rng(i) for i in range(self.num_envs))

    @property
    def np_random_seed(self) -> tuple[int | None, ...]:
        """Each copy's seed (the random one it drew when it was reset without a seed; None before that)."""
        return tuple(self._seeds)

    def _rng(self, i: int) -> np.random.Generator:
        if self._rngs[i] is None:
            self._rngs[i], self._seeds[i] = seeding.np_random()
        return self._rngs[i]

    # ------------------------------------------------------------------ reset

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None):
        """Start new episodes: all copies, or those in ``options["reset_mask"]`` (bool (N,)).

        :param seed: ``None`` (each copy continues its own generator, or gets a random one), an int ``s``
            (copy ``i`` is seeded with ``s + i``), or one seed (or None) per copy
        :param options: None or a dict of :attr:`reset_options` keys
        :return: observations (N, n_obs) and the reset infos (the truth keys, masked to the reset copies)
        """
        options = check_reset_options(options, self.reset_options)
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"give one seed per copy ({n}), got {len(seeds)}")
        mask = options.get("reset_mask")
        if mask is None:
            rows = np.arange(n)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_:
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},), got {mask!r}")
            if not mask.any():
                raise ValueError("options['reset_mask'] must select at least one copy")
            rows = np.flatnonzero(mask)
        for i in rows:
            if seeds[i] is not None:
                self._rngs[i], self._seeds[i] = seeding.np_random(int(seeds[i]))
        self._reset_rows(rows)
        self._started = True
        current = self._inner_observation(None)
        if mask is not None and self._inner_obs is not None:  # the other copies keep what they returned last
            current = self._merge_rows(self._inner_obs, current, rows)
        self._inner_obs = current
        reset = np.zeros(n, dtype=bool)
        reset[rows] = True
        self._settle(reset)
        obs = self._observe(self._inner_obs)
        infos = self._batch_info(self._truth(rows), rows=rows)
        return obs, infos

    def _reset_rows(self, rows: np.ndarray) -> None:
        self.batch.reset([self._rng(int(i)) for i in rows], rows)
        self._measurement = None
        self._ended[rows] = False
        self._episode_steps[rows] = 0

    # ------------------------------------------------------------------ step

    def step(self, actions):
        """Step every copy once (see the class docstring for what happens to copies that ended)."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        a = check_action(actions, (n, *self.single_action_space.shape))
        pending = self._ended.copy()
        if pending.any() and self.autoreset_mode == AutoresetMode.DISABLED:
            raise RuntimeError(
                f"copies {np.flatnonzero(pending).tolist()} ended and autoreset is Disabled: reset them with "
                "reset(options={'reset_mask': mask}) before stepping"
            )
        reward, code, truncated, info, inner_obs = self._advance(a)
        self._episode_steps += 1
        if self.max_episode_steps is not None:
            truncated = truncated | (self._episode_steps >= self.max_episode_steps)
        terminated = code > 0
        ended = (terminated | truncated) & ~pending
        infos = self._batch_info(info, rows=None, code=code)

        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            reset_rows = np.flatnonzero(pending)
            self._ended = ended
        elif self.autoreset_mode == AutoresetMode.SAME_STEP:
            reset_rows = np.flatnonzero(ended)
            if reset_rows.size:
                self._before_autoreset(ended)
                final_obs = self._observe(inner_obs, rows=reset_rows)
                infos["final_obs"] = np.full(n, None, dtype=object)
                for j, i in enumerate(reset_rows):
                    infos["final_obs"][i] = final_obs[j]
                infos["_final_obs"] = ended.copy()
                infos["final_info"] = _select(infos, ended)
                infos["_final_info"] = ended.copy()
        else:
            reset_rows = np.empty(0, dtype=np.int64)
            self._ended = ended

        reset = np.zeros(n, dtype=bool)
        if reset_rows.size:
            self._reset_rows(reset_rows)
            reset[reset_rows] = True
            reward = np.where(reset, 0.0, reward) if self.autoreset_mode == AutoresetMode.NEXT_STEP else reward
            if self.autoreset_mode == AutoresetMode.NEXT_STEP:
                terminated = terminated & ~reset
                truncated = truncated & ~reset
            inner_obs = self._merge_rows(inner_obs, self._inner_observation(None), reset_rows)
            _overwrite_rows(infos, self._truth(reset_rows), reset_rows)
        self._inner_obs = inner_obs
        self._settle(reset)
        return self._observe(inner_obs), reward, terminated, truncated, infos

    # ------------------------------------------------------------------ hooks (the residual env overrides them)

    def _advance(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray], np.ndarray]:
        """One control period of every copy for normalised actions ``a`` (checked, clipped, float64).

        :return: reward, termination code, truncated, the batch info and the batch's observation after the
            step, where a non-finite observation is replaced by the copy's previous one (as the single env
            does: the previous observation is the observation of the previous measurement)
        """
        reward, code, truncated, info = self.batch.step(self.batch.spec.denormalize(a))
        self._measurement = None
        obs = self._inner_observation(self._inner_obs)
        self._inner_obs = obs
        return reward, code, truncated, info, obs

    def _inner_observation(self, previous: np.ndarray | None) -> np.ndarray:
        """The batch's observation now, with non-finite rows replaced from ``previous``."""
        current = getattr(self.batch, "current_observation", None)
        obs = current() if current is not None else self.batch.observation(self.measurement)
        if previous is not None and not np.isfinite(obs).all():
            bad = ~np.isfinite(obs).all(axis=1)
            if bad.any():
                obs = obs.copy()
                obs[bad] = previous[bad]
        return obs

    def _settle(self, reset: np.ndarray) -> None:
        """Called once per step and reset, after the resets (copies ``reset``); the residual env's expert acts."""

    def _before_autoreset(self, ending: np.ndarray) -> None:
        """SameStep: called before the copies ``ending`` are reset, before their final observation is made."""

    def _observe(self, inner_obs: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The observation returned to the agent, from the batch's (of ``rows`` only, if given)."""
        return inner_obs if rows is None else inner_obs[rows]

    @staticmethod
    def _merge_rows(a: np.ndarray, b: np.ndarray, rows: np.ndarray) -> np.ndarray:
        out = a.copy()
        out[rows] = b[rows]
        return out

    # ------------------------------------------------------------------ infos

    def _truth(self, rows: np.ndarray) -> dict[str, np.ndarray]:
        """The batch's truth of copies ``rows`` (a batch may compute it for those rows only)."""
        if self._truth_takes_rows:
            return self.batch.truth(rows)
        return {key: np.asarray(value)[rows] for key, value in self.batch.truth().items()}

    def _batch_info(self, info: Mapping[str, np.ndarray], rows: np.ndarray | None, code: np.ndarray | None = None) -> dict[str, Any]:
        """Gymnasium's vector info: every key as an (N, ...) array and its ``_key`` mask.

        ``rows``: ``info`` holds these copies only (the other copies are zero and masked out, as
        SyncVectorEnv leaves them); ``code``: add ``termination`` (object array) where a copy terminated.
        The arrays of ``info`` are taken over, not copied (a batch returns fresh arrays).
        """
        n = self.num_envs
        out: dict[str, Any] = {}
        if rows is None:
            mask = np.ones(n, dtype=bool)
            mask.flags.writeable = False  # one mask shared by all keys
            for key, value in info.items():
                out[key], out[f"_{key}"] = value, mask
        else:
            mask = np.zeros(n, dtype=bool)
            mask[rows] = True
            mask.flags.writeable = False
            for key, value in info.items():
                value = np.asarray(value)
                full = np.zeros((n,) + value.shape[1:], dtype=value.dtype)
                full[rows] = value
                out[key], out[f"_{key}"] = full, mask
        if code is not None:
            terminated = code > 0
            if terminated.any():
                out["termination"] = self._reason_table[code]  # None where running
                out["_termination"] = terminated
        return out

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One ``rgb_array`` frame per copy (as the single env draws it); None, with a warning, without a
        render mode."""
        if self.render_mode is None:
            gym.logger.warn(f"{type(self).__name__}.render() without a render_mode: make the env with render_mode='rgb_array'")
            return None
        return self.render_env.frames_of(self.batch, self.measurement.last_input)

    def close_extras(self, **kwargs: Any) -> None:
        self._measurement = None


def _select(infos: Mapping[str, Any], rows: np.ndarray) -> dict[str, Any]:
    """The entries of ``infos`` for copies ``rows`` only (the others zeroed and masked out)."""
    out: dict[str, Any] = {}
    for key, value in infos.items():
        if key.startswith("_") or key in ("final_obs", "final_info"):
            continue
        mask = infos[f"_{key}"] & rows
        if not mask.any():
            continue
        if value.dtype == object:
            full = np.full(value.shape, None, dtype=object)
        else:
            full = np.zeros_like(value)
        full[mask] = value[mask]
        out[key] = full
        out[f"_{key}"] = mask
    return out


def _overwrite_rows(infos: dict[str, Any], reset_infos: Mapping[str, Any], rows: np.ndarray) -> None:
    """Give copies ``rows`` (indices) their reset info (``reset_infos``: arrays of those copies): the reset
    keys overwritten, every other key masked out (and zeroed) for them, as SyncVectorEnv builds it.
    Writes into the step info's arrays."""
    cleared: dict[int, np.ndarray] = {}  # masks are shared between keys: clear each one once
    for key in [k for k in infos if not k.startswith("_") and k not in ("final_obs", "final_info")]:
        mask = infos[f"_{key}"]
        if key in reset_infos:
            infos[key][rows] = reset_infos[key]
            if not mask[rows].all():
                mask = mask.copy()
                mask[rows] = True
        else:
            infos[key][rows] = None if infos[key].dtype == object else 0
            if id(mask) not in cleared:
                new = mask.copy()
                new[rows] = False
                new.flags.writeable = False
                cleared[id(mask)] = new
            mask = cleared[id(mask)]
            if not mask.any():
                del infos[key], infos[f"_{key}"]
                continue
        infos[f"_{key}"] = mask


class PlantVectorEnv(BatchVectorEnv):
    """The vector env of any plant whose single env is a :class:`uavgym.envs.base.BatchEnv`: ``num_envs``
    copies of the single env as one batch of its ``batch_type`` (spaces, reward, info and episode end: the
    single env's docstring; autoreset and seeding: :class:`BatchVectorEnv`).

    One class serves every plant: :func:`vector_env_class` binds it to a single env (``single_env``), and
    every plain id registers ``"uavgym.vector.plant:<module>.<EnvClass>"`` as its ``vector_entry_point``
    (:mod:`uavgym.vector.plant`). The single env is built first (its argument checks and spaces are the vector
    env's), then its batch type for N copies (:meth:`make_batch`).

    :param num_envs: number of copies N
    :param autoreset_mode: ``"NextStep"`` (default), ``"SameStep"`` or ``"Disabled"``
    :param max_episode_steps: optional extra truncation (the env truncates itself at the scenario's duration)
    :param threads: threads the compiled step may use for large N (``N / threads >= 1024``); the results
        do not depend on it
    :param env_kwargs: the single env's arguments (``scenario``, ``params``, ``reward``, ``render_mode``, ...)
    """

    single_env: type[gym.Env]

    def __init__(
        self,
        num_envs: int = 1,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        threads: int = 1,
        **env_kwargs: Any,
    ) -> None:
        if not (isinstance(num_envs, int) and num_envs >= 1):
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if not (isinstance(threads, int) and threads >= 1):
            raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
        single = self.single_env(**env_kwargs)
        batch = self.make_batch(single, num_envs)
        batch.threads = threads
        super().__init__(
            batch,
            single.observation_space,
            single.action_space,
            single.termination_reasons,
            autoreset_mode=autoreset_mode,
            max_episode_steps=max_episode_steps,
            render_env=single,
        )
        self.scenario = single.scenario
        self.params = single.params

    @staticmethod
    def make_batch(single: gym.Env, num_envs: int) -> Any:
        """The single env's batch type built for ``num_envs`` copies of its scenario and reward."""
        return type(single.batch)(single.scenario, num_envs, single.batch.reward_weights)


@lru_cache(maxsize=None)
def vector_env_class(single_env: type[gym.Env]) -> type[PlantVectorEnv]:
    """:class:`PlantVectorEnv` bound to ``single_env`` (one class per env class, named ``<Env>Vector``)."""
    return type(f"{single_env.__name__}Vector", (PlantVectorEnv,), {
        "single_env": single_env, "__module__": "uavgym.vector.plant", "__qualname__": f"{single_env.__name__}Vector",
        "__doc__": f"``num_envs`` copies of :class:`{single_env.__module__}.{single_env.__name__}` as one batch "
                   f"(:class:`uavgym.vector.base.PlantVectorEnv`).",
    })
