"""The plant batch: N copies of one plant in one scenario, and the one step every plant runs.

:class:`PlantBatch` writes the step of every plant once: check the command, move the time on, run the plant's
control period (saturation, integration, envelope), do the bookkeeping (state, last input, episode-start
flags, effects, truncation at the scenario's duration), compute the bounded reward
(:class:`uavgym.rewards.TrackingReward`) and the info, and return a :class:`BatchStep`. ``reset`` is written
once too. A plant fills in hooks:

- :meth:`PlantBatch.control_spec` (sample time, input range, nominal model, observation size),
  :meth:`PlantBatch.setup` (per-copy parameters and the scenario's effects, in their draw order) and
  :meth:`PlantBatch.draw_copy` (one copy's initial state and plant parameters);
- the dynamics, either :meth:`PlantBatch.derivatives` (batch-first ``x_dot``; the base saturates, integrates
  with RK4 under zero-order hold, :mod:`uavgym.integrators`, and applies :attr:`PlantBatch.envelope`), or a
  whole compiled :meth:`PlantBatch.period` (the plant's kernel in ``uavgym/kernels``: the same steps, one copy
  at a time);
- :meth:`PlantBatch.reference_rows` (the reference and two derivatives; by default the scenario's reference of
  the time alone, from a table of every step), :meth:`PlantBatch.output` (the exact measured outputs: the
  state, or a delayed one), :meth:`PlantBatch.observation`,
  :meth:`PlantBatch.truth` (the info of the state; its ``tracking_error`` is what the reward scores unless
  :meth:`PlantBatch.scored_error` says otherwise), and, for a plant that keeps something of the current
  state, :meth:`PlantBatch.after_reset`;
- the class attributes :attr:`PlantBatch.termination_reasons` and :attr:`PlantBatch.default_reward`.

The env (:class:`uavgym.envs.base.BatchEnv`) is the batch for one copy; the vector env
(:class:`uavgym.vector.base.PlantVectorEnv`) the same batch for N copies. Every plant's batch is built as
``Batch(scenario, num_envs, reward)``; the plant's parameters are part of its scenario.
"""

from __future__ import annotations

import contextlib
from abc import ABC, abstractmethod
from functools import cached_property
from typing import Any, Callable, ClassVar, Mapping, NamedTuple, Sequence

import numpy as np

from uavgym import kernels
from uavgym.control import ControlSpec, Measurement
from uavgym.effects.protocol import Effect
from uavgym.effects.saturation import saturate_about
from uavgym.envs.base import KeptObservation
from uavgym.integrators import integrate_zoh, substeps_for
from uavgym.kernels import python_of
from uavgym.rewards import TrackingReward

NON_FINITE = 1
"""The termination code of a state that is no longer finite (the simulation diverged); every plant's."""

REFERENCE_TABLE_MAX_STEPS = 100_000
"""The default :meth:`PlantBatch.reference_rows` keeps the reference of at most this many steps of an episode
in a table (at most ~10 MB for 4 channels)."""


class BatchStep(NamedTuple):
    """What one control period of every copy gives (:meth:`PlantBatch.step`)."""

    reward: np.ndarray
    """(N,) the bounded reward of the period"""
    code: np.ndarray
    """(N,) int: 0 while flying, else a key of the batch's ``termination_reasons``"""
    truncated: np.ndarray
    """(N,) bool: the episode reached the scenario's duration"""
    info: dict[str, np.ndarray]
    """fresh (N, ...) arrays: the truth after the step, ``applied_input``, ``commanded_input``, ``saturated``
    and what the plant adds"""


class Period(NamedTuple):
    """One control period of every copy, as a plant's :meth:`PlantBatch.period` computes it."""

    x: np.ndarray
    """(N, n) the states at the end of the period"""
    applied: np.ndarray
    """(N, m) the input held over the period (saturated, physical units)"""
    saturated: np.ndarray
    """(N, m) bool: the channels at their limit"""
    code: np.ndarray
    """(N,) int termination code of the new state"""
    info: dict[str, np.ndarray] | None = None
    """the truth after the period (``truth()`` of the new state) if the kernel computed it, else None"""
    observation: np.ndarray | None = None
    """the float32 observation of the new (exact) measurement if the kernel computed it, else None"""
    extra: dict[str, np.ndarray] | None = None
    """info entries the plant adds after the base's (the input that acted through a delay line, a tension)"""


class PlantBatch(KeptObservation, ABC):
    """N copies of one plant in one scenario, stepped together (see the module docstring for the hooks).

    :param scenario: the plant's scenario (its :attr:`scenario_type`), holding the plant's parameters
    :param num_envs: copies N
    :param reward: reward weights; :attr:`default_reward` when None
    """

    scenario_type: ClassVar[type]
    """The scenario class this plant runs."""
    termination_reasons: ClassVar[Mapping[int, str]]
    """Termination code -> text for ``info["termination"]``; code 1 is :data:`NON_FINITE`."""
    default_reward: ClassVar[TrackingReward]
    """The reward weights when the user gives none."""
    state_size: ClassVar[int]
    """Entries of the state x."""
    drawn: ClassVar[tuple[str, ...]] = ("x",)
    """The per-copy arrays (first axis N) that :meth:`draw_copy` sets."""
    disturbance_channels: ClassVar[int] = 0
    """Channels of the effect the plant applies (the zeros of :meth:`disturbance_value` without one)."""
    envelope: ClassVar[Sequence[tuple[slice, float]]] = ()
    """The default :meth:`termination_code`'s table: entry ``j`` is (state columns, bound), and a finite state
    with ``|x[columns]| > bound`` ends the episode with code ``2 + j`` (the first entry that holds)."""

    def __init__(self, scenario: Any, num_envs: int = 1, reward: TrackingReward | None = None) -> None:
        if not isinstance(scenario, self.scenario_type):
            raise TypeError(f"{type(self).__name__} runs a {self.scenario_type.__name__}, got {type(scenario).__name__}")
        if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if reward is not None and not isinstance(reward, TrackingReward):
            raise TypeError(f"reward must be a TrackingReward, got {type(reward).__name__}")
        self.scenario = scenario
        self.num_envs = int(num_envs)
        self.reward_weights = reward if reward is not None else self.default_reward
        self.dt = scenario.control_period
        self.substeps = substeps_for(scenario.control_period, scenario.physics_step)
        self.spec = self.control_spec()
        low, high = np.asarray(self.spec.input_low, dtype=float), np.asarray(self.spec.input_high, dtype=float)
        self.input_center, self.input_half = 0.5 * (low + high), 0.5 * (high - low)
        #: the input the effort E = mean(((u - trim) / half range)^2) is measured from (the middle of the range
        #: unless the plant sets its trim in :meth:`setup`)
        self.input_trim = self.input_center
        #: the input held before t = 0, the ``last_input`` of a reset copy (zero unless the plant sets it)
        self.input_rest = np.zeros(self.spec.num_inputs)
        n = self.num_envs
        self.x = np.zeros((n, self.state_size))
        self.t = np.zeros(n)
        self.step_count = np.zeros(n, dtype=np.int64)
        self.first = np.ones(n, dtype=bool)
        #: the effect the plant applies (:class:`~uavgym.effects.protocol.Effect`; None: none), set by :meth:`setup`
        self.disturbance: Effect | None = None
        #: the measurement noise added to the outputs (None: exact measurements), set by :meth:`setup`
        self.noise: Effect | None = None
        #: run :meth:`period`'s kernel compiled (True) or as its Python source (False): the same arithmetic
        self.use_kernel = True
        #: threads a compiled period may use for large batches (results do not depend on it)
        self.threads = 1
        self._reference_now: np.ndarray | None = None
        self._reference_key: np.ndarray | None = None
        self._draws_nothing: bool | None = None
        self._reset_reference: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # (t, rows, reference)
        self._fixed_draw: tuple[tuple[str, np.ndarray], ...] = ()  # (name, the one draw's value) per drawn array
        #: the batch's effects in their draw order (reset in this order, advanced once per step): those
        #: :meth:`setup` sets, else :attr:`disturbance` and :attr:`noise`
        self.effects: tuple[Effect, ...] = ()
        self.setup()
        self.last_input = np.tile(self.input_rest, (n, 1))
        self.keeps_observation = self.noise is None
        if not self.effects:
            self.effects = tuple(e for e in (self.disturbance, self.noise) if e is not None)

    @property
    def params(self) -> Any:
        """The plant's parameters as simulated: the scenario's ``plant`` (also the controllers' model, the
        control spec's) unless the plant says otherwise."""
        return self.scenario.plant

    # ------------------------------------------------------------------ hooks

    @abstractmethod
    def control_spec(self) -> ControlSpec:
        """The control spec of this plant (``observe=self.observation``)."""

    @abstractmethod
    def setup(self) -> None:
        """Per-copy parameter arrays and the scenario's effects (:attr:`disturbance`, :attr:`noise`; a plant
        with other effects sets :attr:`effects` too, all of them in their draw order)."""

    @abstractmethod
    def draw_copy(self, rng: np.random.Generator, row: int) -> None:
        """The initial state and plant parameters of copy ``row`` (the arrays named in :attr:`drawn`), from
        ``rng`` (before the effects draw theirs)."""

    def draw(self, rngs: Sequence[np.random.Generator], rows: np.ndarray) -> None:
        """:meth:`draw_copy` of each copy ``rows[j]`` from ``rngs[j]``. A scenario whose draws take no random
        number (found on the first reset by drawing from a generator and checking that its state did not move)
        sets every copy from the values of that one draw, kept, without a loop or a new draw: the same values
        (a draw that takes no random number is a function of the scenario alone)."""
        if self._draws_nothing is None:
            probe = np.random.default_rng(0)
            before = probe.bit_generator.state
            self.draw_copy(probe, rows[0])
            self._draws_nothing = probe.bit_generator.state == before
            if self._draws_nothing:
                self._fixed_draw = tuple((name, getattr(self, name)[rows[0]].copy()) for name in self.drawn)
        if not self._draws_nothing:
            for rng, row in zip(rngs, rows):
                self.draw_copy(rng, row)
            return
        for name, value in self._fixed_draw:
            getattr(self, name)[rows] = value

    def disturbance_value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The applied disturbance (N, m_d) at the copies' times ``t`` (of copies ``rows`` only, ``t`` their
        times, if given); zeros without one."""
        if self.disturbance is None:
            return np.zeros((t.shape[0], self.disturbance_channels))
        return self.disturbance.value(t, rows)

    def derivatives(self, x: np.ndarray, u: np.ndarray, t: np.ndarray) -> np.ndarray:
        """x_dot (N, n) of states ``x`` under the held input ``u`` at times ``t`` (N,), for the default
        :meth:`period`; a plant with a compiled period does not need it."""
        raise NotImplementedError(f"{type(self).__name__} has neither derivatives() nor its own period()")

    def period(self, command: np.ndarray, t0: np.ndarray) -> Period:
        """One control period of every copy from times ``t0``: the command saturated to the input range
        (:func:`~uavgym.effects.saturation.saturate_about`), ``substeps`` RK4 steps of :meth:`derivatives`
        with it held, and the :meth:`termination_code` of the new state. ``self.t`` already holds the times
        after the period."""
        applied, saturated = saturate_about(command, self.input_center, self.input_half)
        with np.errstate(all="ignore"):
            x = integrate_zoh(lambda x, tau: self.derivatives(x, applied, t0 + tau), self.x, self.dt, self.substeps)
        return Period(x, applied, saturated, self.termination_code(x))

    def termination_code(self, x: np.ndarray) -> np.ndarray:
        """(N,) code of states ``x``: :data:`NON_FINITE` where not finite, else by :attr:`envelope`, else 0."""
        code = np.where(np.isfinite(x).all(axis=1), 0, NON_FINITE)
        with np.errstate(invalid="ignore"):
            for j in range(len(self.envelope) - 1, -1, -1):
                columns, bound = self.envelope[j]
                code = np.where((code == 0) & (np.abs(x[:, columns]) > bound).any(axis=1), 2 + j, code)
        return code

    def reference_rows(self, rows: np.ndarray | slice) -> np.ndarray:
        """The reference and its first two derivatives (n, 3, k) of copies ``rows`` at their current time.

        By default the scenario's reference, a function of the time alone, ``scenario.reference(t)``: looked
        up in :attr:`reference_table` by step count (t = step_count * dt, the table's k * dt: the same
        products, so the same bits), evaluated at ``t`` for a step past the table. A plant whose reference
        differs between copies overrides it."""
        try:
            return np.take(self.reference_table, self.step_count[rows], axis=0)  # (a third of table[k]'s time)
        except IndexError:  # a step past the table: a longer episode than the scenario's, or than the cap
            return self.scenario.reference(self.t[rows])

    @cached_property
    def reference_table(self) -> np.ndarray:
        """``scenario.reference(k * dt)`` of the steps k = 0, 1, ... of an episode (the scenario's ``num_steps``
        + 1 of them, at most :data:`REFERENCE_TABLE_MAX_STEPS`), (K, 3, k): made on first use."""
        steps = np.arange(min(self.scenario.num_steps, REFERENCE_TABLE_MAX_STEPS) + 1)
        return self.scenario.reference(steps * self.dt)

    def output(self, rows: np.ndarray | slice) -> np.ndarray:
        """The exact measured outputs (n, n_y) of copies ``rows`` now (a new array): the state by default."""
        return self.x[rows].copy()

    def scored_error(self, info: Mapping[str, np.ndarray]) -> np.ndarray:
        """The error (N, k) the reward scores, from the step's info: its ``tracking_error`` by default."""
        return info["tracking_error"]

    @abstractmethod
    def observation(self, m: Measurement) -> np.ndarray:
        """The flat float32 observation (N, n_obs) built from a measurement."""

    @abstractmethod
    def truth(self, rows: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Hidden truth now (of copies ``rows`` only, if given), fresh arrays; ``tracking_error`` is scored."""

    def after_reset(self, rows: np.ndarray) -> None:
        """Called by :meth:`reset` once copies ``rows`` have their new state, time, last input and effects (and
        the kept reference is theirs), before their kept observation is made again from :meth:`output`: a plant
        that keeps something of the current state makes the reset copies' anew here. Nothing by default."""

    # ------------------------------------------------------------------ written once

    def run_kernel(self, kernel: Callable[..., None], per_copy: tuple[np.ndarray, ...], shared: tuple) -> None:
        """``kernel(*per_copy, *shared)``, compiled (or its Python source when :attr:`use_kernel` is False or
        kernels are off, with numpy's floating-point warnings off: a diverging copy gives inf and nan there,
        silently, as it does compiled), split by copies over :attr:`threads` threads for large batches
        (``per_copy``: arrays (n, ...) of the same copies, inputs and outputs; a kernel treats each copy on its
        own, so the result does not depend on the split)."""
        compiled = self.use_kernel and kernels.enabled()
        run = kernel if compiled else python_of(kernel)
        with contextlib.nullcontext() if compiled else np.errstate(all="ignore"):
            if self.threads == 1:
                run(*per_copy, *shared)
                return
            kernels.for_row_chunks(lambda r: run(*(a[r] for a in per_copy), *shared), len(per_copy[0]), self.threads)

    def reference(self, rows: np.ndarray | None = None) -> np.ndarray:
        """The reference of every copy now, (N, 3, k), evaluated once per step; of copies ``rows`` only if given
        (then evaluated for those copies alone unless this step's is at hand)."""
        if rows is not None:
            rows = np.asarray(rows, dtype=int)
        if self._reference_key is not self.t:
            if rows is not None:
                kept = self._reset_reference
                if kept is not None and kept[0] is self.t and np.array_equal(kept[1], rows):
                    return kept[2].copy()  # the last reset's copies, whose reference it evaluated
                return self.reference_rows(rows)
            self._reference_now = self.reference_rows(slice(None))
            self._reference_key = self.t
        return self._reference_now if rows is None else self._reference_now[rows]

    def measurement(self) -> Measurement:
        """What the vehicles measure now: the outputs (plus the scenario's measurement noise, one sample per
        step), the reference with two derivatives, the input applied over the last period, episode starts."""
        y = self.output(slice(None))
        if self.noise is not None:
            y += self.noise.value(self.t)
        return Measurement(
            t=self.t.copy(), y=y, reference=self.reference().copy(), last_input=self.last_input.copy(),
            first=self.first.copy(),
        )

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """Start new episodes in copies ``rows``, copy ``rows[j]`` drawing from ``rngs[j]``: the plant's draws
        (:meth:`draw`), then each effect's, in :attr:`effects` order (fixed, so seeds reproduce)."""
        rows = np.asarray(rows, dtype=int)
        if rows.size == 0:
            return
        self.draw(rngs, rows)
        for effect in self.effects:
            effect.reset(rngs, rows)
        self.t[rows] = 0.0
        self.step_count[rows] = 0
        self.last_input = self.last_input.copy()  # the last step's info holds the old array
        self.last_input[rows] = self.input_rest
        self.first[rows] = True
        self._reset_reference = None
        if self._reference_key is self.t or self._obs_key is self.t:
            # refresh the kept reference and observation of the reset copies only; their reference is kept
            # until the next step for their truth (reference(rows))
            reference = self.reference_rows(rows)
            self._reset_reference = (self.t, rows.copy(), reference)
            if self._reference_key is self.t:
                self._reference_now[rows] = reference
        self.after_reset(rows)
        if self._obs_key is self.t:
            self._obs_now = self._obs_now.copy()  # the last step returned the old array
            exact = Measurement(
                t=self.t[rows], y=self.output(rows), reference=self._reset_reference[2],
                last_input=self.last_input[rows], first=self.first[rows],
            )
            self._obs_now[rows] = self.observation(exact)

    def step(self, command: np.ndarray) -> BatchStep:
        """One control period of every copy for physical input commands (N, m)."""
        command = np.ascontiguousarray(command, dtype=float)
        if command.shape != self.last_input.shape:
            raise ValueError(f"command must have shape {self.last_input.shape}, got {command.shape}")
        t0 = self.t
        self.step_count += 1
        self.t = self.step_count * self.dt
        out = self.period(command, t0)
        self.x, self.last_input = out.x, out.applied
        self.first[:] = False
        for effect in self.effects:
            effect.advance()
        if out.observation is not None:
            self._keep_observation(out.observation)
        info = out.info if out.info is not None else self.truth()
        reward = self.reward_weights.of_inputs(
            self.scored_error(info), out.applied, self.input_trim, self.input_half, out.saturated, out.code,
        )
        info.update(applied_input=out.applied, commanded_input=command.copy(), saturated=out.saturated)
        if out.extra is not None:
            info.update(out.extra)
        return BatchStep(reward, out.code, self.step_count >= self.scenario.num_steps, info)
