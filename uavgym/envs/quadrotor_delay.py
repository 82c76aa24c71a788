"""``uavgym/QuadrotorDelay-v0``: quadrotor (or one axis of it) with input and measurement delays (paper 002)."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from uavgym import kernels, metrics
from uavgym.control import ControlSpec, Measurement
from uavgym.envs.base import BatchEnv, KeptObservation
from uavgym.effects.delay import TimeDelayState
from uavgym.effects.disturbances import FilteredWhiteNoiseState, StepDisturbanceState, with_step
from uavgym.effects.noise import MeasurementNoiseState
from uavgym.effects.saturation import saturate_about
from uavgym.integrators import integrate_zoh, substeps_for
from uavgym.plants import quadrotor_delay as plant
from uavgym.render import Scene, aerospace_rotation
from uavgym.rewards import TrackingReward
from uavgym.scaling import fine_error
from uavgym.scenarios.quadrotor_delay import DelayScenario, get_scenario

OBS_ERROR = 0.05
"""Tracking-error scale of the observation (rad, or m for the height)."""

EXPERT_ERROR = 0.05
"""The paper's expert's steady-state RMS error (rad, and m for the height), one number for every channel
(the scenarios track one to four channels): on ``randomized`` (t >= 2 s, calibration seeds 500-504:
``python benchmarks/error_scales.py``) it is 0.033 / 0.022 / 0.090 / 0.010 for phi, theta, psi, z, whose RMS
over the four channels is 0.049. The
reward's error scale and the scale of the fine error in the observation."""

DEFAULT_REWARD = TrackingReward(error_scale=EXPERT_ERROR)
"""The delay env's reward weights (:mod:`uavgym.rewards`; scale :data:`EXPERT_ERROR` on every channel, other
weights the defaults)."""

TERMINATION_REASONS = {
    1: "non-finite state (the simulation diverged)",
    2: f"angle beyond {plant.MAX_TILT} rad (|phi|, |theta|, or |y| of the double integrator)",
    3: f"angular rate beyond {plant.MAX_RATE} rad/s",
    4: f"height beyond +-{plant.MAX_ALTITUDE} m of the start",
}


class DelayBatch(KeptObservation):
    """N copies of a paper-002 plant with delays in one scenario, stepped together (the env's batch-first core).

    Per control period: the command is saturated (:func:`uavgym.effects.saturation.saturate_about`, around the
    middle of each input's range), pushed into the input delay line, and the input that comes out (the one
    applied h1 earlier) drives the plant, held over the period with the disturbance sampled at the
    period's start (zero-order hold of both); RK4 sub-steps integrate the plant. The new state goes into the
    measurement delay line; what comes out is the measurement. Before t = 0 the plant was at rest at x(0)
    under the trim input (hover thrust), which fills both lines at reset.

    Same interface as :class:`uavgym.envs.quadrotor_attitude.AttitudeBatch`: ``reset(rngs, rows)``,
    ``measurement()``, ``observation(m)``, ``current_observation()``, ``truth(rows)``, ``step(command)``,
    ``spec``.
    """

    def __init__(self, scenario: DelayScenario, num_envs: int, reward: TrackingReward) -> None:
        p = scenario.plant
        self.scenario, self.params, self.num_envs, self.reward_weights = scenario, p, num_envs, reward
        self.dt = scenario.control_period
        self.substeps = substeps_for(scenario.control_period, scenario.physics_step)
        self.m, self.n = scenario.channels, len(p.state_names)
        self.quadrotor = isinstance(p, plant.QuadrotorParams)
        self.low, self.high = p.input_low, p.input_high
        self.center, self.half = 0.5 * (self.low + self.high), 0.5 * (self.high - self.low)
        self.trim = p.trim
        self.position_index = np.asarray(p.position_index)
        self.model = scenario.model()
        self.spec = ControlSpec(
            dt=self.dt,
            input_low=self.low.copy(),
            input_high=self.high.copy(),
            model=self.model,
            input_names=tuple(p.input_names),
            observe=self.observation,
            observation_size=self.n + 4 * self.m,
        )
        state_scale = p.obs_scale()
        self._obs_scale = np.concatenate(
            [state_scale, state_scale[self.position_index], np.full(self.m, OBS_ERROR)]
        )
        self.delay = TimeDelayState(scenario.delay, num_envs, self.dt, self.m, p.state_axis)
        self.gust = FilteredWhiteNoiseState(scenario.gust, num_envs, self.dt) if scenario.gust is not None else None
        self.load = with_step(StepDisturbanceState(scenario.load, num_envs) if scenario.load is not None else None,
                              scenario.step_disturbance, num_envs)
        self.noise = (MeasurementNoiseState(scenario.measurement_noise, num_envs)
                      if scenario.measurement_noise is not None else None)
        self.keeps_observation = self.noise is None
        self.x = np.zeros((num_envs, self.n))
        self.y = np.zeros((num_envs, self.n))
        self.t = np.zeros(num_envs)
        self.step_count = np.zeros(num_envs, dtype=np.int64)
        self.last_input = np.tile(self.trim, (num_envs, 1))
        self.first = np.ones(num_envs, dtype=bool)
        self.gain_scale = np.ones((num_envs, self.m))
        # Performance internals (none changes a result): the observation of the current measurement is kept
        # once a step has computed it (reset refreshes the reset copies only); the quadrotor plant is
        # integrated by its compiled twin when kernels are on.
        #: integrate the quadrotor plant with :func:`uavgym.kernels.quadrotor_delay.integrate_quadrotor`
        #: (same arithmetic, one loop over the copies). False: the numpy code (the specification).
        self.use_kernel = kernels.enabled() and self.quadrotor
        self._fixed_start = _starts_fixed(scenario)

    # ---------------------------------------------------------------- episode start

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """Start new episodes in copies ``rows``, copy ``rows[j]`` drawing from ``rngs[j]``.

        Draw order per copy (fixed, so seeds reproduce): initial state, plant-gain factor, delays, gusts,
        load steps, measurement noise.
        """
        rows = np.asarray(rows, dtype=int)
        rngs = list(rngs)
        if self._fixed_start is not None:  # the scenario draws neither: set what the draws below give
            self.x[rows], self.gain_scale[rows] = self._fixed_start
        else:
            for rng, row in zip(rngs, rows):
                self.x[row] = self.scenario.sample_initial_state(rng)
                self.gain_scale[row] = self.scenario.sample_gain_scale(rng)
        self.delay.reset(rngs, rows, self.trim, self.x[rows])
        if self.gust is not None:
            self.gust.reset(rngs, rows)
        if self.load is not None:
            self.load.reset(rngs, rows)
        if self.noise is not None:
            self.noise.reset(rngs, rows)
        self.y = self.y.copy()
        self.y[rows] = self.x[rows]
        kept = self._obs_now if self._obs_key is self.t else None
        self.t = self.t.copy()
        self.t[rows] = 0.0
        self.step_count[rows] = 0
        self.last_input = self.last_input.copy()
        self.last_input[rows] = self.trim
        self.first[rows] = True
        if kept is not None:  # refresh the kept observation of the reset copies only
            kept = kept.copy()  # the last step returned the old array
            kept[rows] = self.observation(self._measurement_rows(rows))
            self._keep_observation(kept)

    # ---------------------------------------------------------------- what is known

    @property
    def plant_input_steps(self) -> np.ndarray:
        """The plant's input delay of each copy and channel (N, m), control periods."""
        return self.delay.input_steps

    def disturbance_now(self) -> np.ndarray:
        """True w (N, m) held over the period that starts now (input units; acceleration for (35))."""
        w = np.zeros((self.num_envs, self.m))
        if self.gust is not None:
            w = w + self.gust.value(self.t)
        if self.load is not None:
            w = w + self.load.value(self.t)
        return w

    def reference_at(self, t: np.ndarray) -> np.ndarray:
        """r and its first two derivatives, (N, 3, m)."""
        return self.scenario.reference(t)

    def measurement(self) -> Measurement:
        """What the vehicle knows now: the state measured h2 late, y(t) = x(t - h2) (1), plus the scenario's
        ``measurement_noise`` if any (:class:`~uavgym.effects.noise.MeasurementNoiseState`, one sample per step)."""
        y = self.y.copy()
        if self.noise is not None:
            y += self.noise.at(self.step_count)
        return Measurement(
            t=self.t.copy(),
            y=y,
            reference=self.reference_at(self.t),
            last_input=self.last_input.copy(),
            first=self.first.copy(),
        )

    def _measurement_rows(self, rows: np.ndarray, reference: np.ndarray | None = None) -> Measurement:
        """``measurement()`` of copies ``rows`` only (not copied: for computing, not for keeping)."""
        return Measurement(
            t=self.t[rows],
            y=self.y[rows],
            reference=self.reference_at(self.t[rows]) if reference is None else reference,
            last_input=self.last_input[rows],
            first=self.first[rows],
        )

    def observation(self, m: Measurement) -> np.ndarray:
        """Normalised flat observation (N, n + 4 m) built from a measurement (see the env docstring)."""
        ref = m.reference[:, 0]
        err = m.y[:, self.position_index] - ref
        scaled = np.concatenate([m.y, ref, err], axis=1) / self._obs_scale
        u = self.spec.normalize(m.last_input)
        return np.concatenate([scaled, u, fine_error(err, EXPERT_ERROR)], axis=1).astype(np.float32)

    def truth(self, rows: np.ndarray | None = None, reference: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Hidden truth for metrics at the current time (of the copies ``rows`` only, if given).

        ``reference``: ``reference_at(self.t)`` if the caller has it (all copies).
        """
        if rows is not None:
            rows = np.asarray(rows, dtype=int)
            ref = self.reference_at(self.t[rows])[:, 0]
            out = self.x[rows][:, self.position_index]
            return {
                "time": self.t[rows],
                "state": self.x[rows],
                "output": out,
                "reference": ref,
                "tracking_error": out - ref,
                "disturbance": self.disturbance_now()[rows],
            }
        ref = (self.reference_at(self.t) if reference is None else reference)[:, 0]
        out = self.x[:, self.position_index]
        return {
            "time": self.t.copy(),
            "state": self.x.copy(),
            "output": out,
            "reference": ref,
            "tracking_error": out - ref,
            "disturbance": self.disturbance_now(),
        }

    # ---------------------------------------------------------------- one control period

    def _integrate(self, acting: np.ndarray, w: np.ndarray) -> np.ndarray:
        p = self.params
        if self.quadrotor:
            inertia = np.ascontiguousarray(p.I / self.gain_scale[:, :3])
            mass = p.mass / self.gain_scale[:, 3]
            omega_r = plant.rotor_speed_sum(acting, p)
            if self.use_kernel:
                from uavgym.kernels import quadrotor_delay as kernel

                out = np.empty_like(self.x)
                with np.errstate(all="ignore"):
                    jr = p.rotor_inertia * omega_r
                    kernel.integrate_quadrotor(
                        self.x, np.ascontiguousarray(acting), np.ascontiguousarray(w, dtype=float), inertia,
                        np.ascontiguousarray(mass), jr, self.dt, self.substeps, out,
                    )
                return out

            def f(x: np.ndarray, tau: float) -> np.ndarray:
                return plant.quadrotor_derivatives(x, acting, w, inertia, mass, p.rotor_inertia, omega_r)
        else:
            b = p.b * self.gain_scale

            def f(x: np.ndarray, tau: float) -> np.ndarray:
                return plant.double_integrator_derivatives(x, acting, w, b)

        with np.errstate(all="ignore"):
            return integrate_zoh(f, self.x, self.dt, self.substeps)

    def step(self, command: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Apply physical commands (N, m) for one control period.

        :return: reward (N,), termination code (N,) (0 = running, else a key of ``TERMINATION_REASONS``),
            truncated (N,), and the truth after the step plus ``applied_input`` (the saturated command, which
            enters the delay line), ``delayed_input`` (the input that acted on the plant over the step,
            u(t - h1)), ``commanded_input`` and ``saturated``.
        """
        command = np.asarray(command, dtype=float)
        if command.shape != (self.num_envs, self.m):
            raise ValueError(f"command must have shape {(self.num_envs, self.m)}, got {command.shape}")
        applied, sat_mask = saturate_about(command, self.center, self.half)
        acting = self.delay.input_line.push(applied)
        w = self.disturbance_now()
        if self.gust is not None:
            self.gust.advance()
        x_new = self._integrate(acting, w)
        self.step_count = self.step_count + 1
        self.t = self.step_count * self.dt
        self.x = x_new
        self.y = self.delay.output_line.push(x_new)
        self.last_input = applied
        self.first = np.zeros(self.num_envs, dtype=bool)

        finite = np.isfinite(x_new).all(axis=1)
        size = np.nan_to_num(np.abs(x_new), nan=np.inf)
        if self.quadrotor:
            tilt = (size[:, :2] > plant.MAX_TILT).any(axis=1)
            fast = (size[:, 3:6] > plant.MAX_RATE).any(axis=1)
            high = size[:, 6] > plant.MAX_ALTITUDE
        else:
            tilt = size[:, 0] > plant.MAX_TILT
            fast = size[:, 1] > plant.MAX_RATE
            high = np.zeros(self.num_envs, dtype=bool)
        code = np.where(finite, np.where(tilt, 2, np.where(fast, 3, np.where(high, 4, 0))), 1)
        truncated = self.step_count >= self.scenario.num_steps

        reference = self.reference_at(self.t)
        info = self.truth(reference=reference)
        rw = self.reward_weights
        effort = np.mean(((applied - self.trim) / self.half) ** 2, axis=1)
        reward = rw(info["tracking_error"], effort, sat_mask, code)
        info.update(applied_input=applied, delayed_input=acting, commanded_input=command.copy(), saturated=sat_mask)
        # the observation of the new measurement, kept for current_observation()
        self._keep_observation(self.observation(self._measurement_rows(slice(None), reference)))
        return reward, code, truncated, info


def _starts_fixed(scenario: DelayScenario) -> tuple[np.ndarray, np.ndarray] | None:
    """``(x0, gain factors)`` of every copy's start if the scenario draws no random number for them at reset
    (what the first two draws of ``DelayBatch.reset`` give), else None. Found by running the draws on a
    generator and checking that its state did not move."""
    rng = np.random.default_rng(0)
    before = rng.bit_generator.state
    x0, gain = scenario.sample_initial_state(rng), scenario.sample_gain_scale(rng)
    return (x0, gain) if rng.bit_generator.state == before else None


class QuadrotorDelayEnv(BatchEnv):
    """Quadrotor attitude and height (or one axis of it) with input and measurement delays (paper 002).

    Plants (:mod:`uavgym.plants.quadrotor_delay`): the rotational model (32) with the gyroscopic term
    J_r Omega and the altitude model (33) (``paper-hover``, ``flight``, ``randomized``), or one axis as the
    double integrator (35) (``siso``). The input reaches the plant h1 late and the state is measured h2 late
    (:mod:`uavgym.effects.delay`, exact at the control period); wind gusts (low-pass filtered white noise)
    and input load steps disturb it. The task is to follow the reference (angles, height) from delayed
    measurements only.

    ## Action space

    ``Box(-1, 1, (m,), float32)``, m = 1 (``siso``) or 4: normalised inputs mapped affinely onto each input's
    range, ``u = low + (a + 1)(high - low)/2``: torques +-(0.733, 0.733, 0.153) N m and thrust [0, 2 m g] for
    the OS4 vehicle, +-0.733 N m for ``siso`` (our choices, :class:`~uavgym.plants.quadrotor_delay.QuadrotorParams`).
    Actions outside [-1, 1], non-finite or of the wrong shape raise.

    ## Observation space

    ``Box(-inf, inf, (n + 4 m,), float32)`` (6 for ``siso``, 24 otherwise), built only from the delayed
    measurement y(t) = x(t - h2) and the reference:

    | block | quantity | scale |
    |---|---|---|
    | n | measured state (angles, rates, height, climb rate) | / 0.5 rad, 2 rad/s, 1 m, 1 m/s |
    | m | reference r(t) | / 0.5 rad or 1 m |
    | m | measured position - reference | / 0.05 rad (m) |
    | m | the input applied over the last period (before the input delay) | normalised to [-1, 1] |
    | m | fine error asinh((measured position - reference) / s) | s = :data:`EXPERT_ERROR` = 0.05 rad (m) |

    Controllers get the same information as a :class:`uavgym.control.Measurement` through
    ``env.unwrapped.measurement``; ``control_spec.model`` (a
    :class:`~uavgym.scenarios.quadrotor_delay.DelayModel`) tells them the nominal model, the delays they
    design for (h_model) and the experiment's omega_c and T_f.

    ## Reward

    The bounded two-scale reward of :mod:`uavgym.rewards` (:data:`DEFAULT_REWARD`) on the true error
    e = output - reference (rad, and m for the height), one scale s = :data:`EXPERT_ERROR` = 0.05 for every
    channel, effort E = mean(((u - trim) / half range)^2) of the applied input, S = fraction of saturated
    inputs: with q = mean_i (e_i / s)^2, b(q) = q / (1 + q) and c = [b(q) + b(q / 100^2)] / 2,
    ``r = 1 - (c + 0.01 E + 0.1 S) / 1.11`` in [0, 1] on every step alive and ``r = -1`` on the step that
    terminates the episode, so ending early never pays.

    ## Scenarios

    ``siso``, ``paper-hover`` (default), ``flight``, ``randomized``
    (:mod:`uavgym.scenarios.quadrotor_delay`, which says what is the paper's and what is ours).

    ## Episode end

    ``terminated`` when the state goes non-finite, an angle exceeds 1.2 rad, a rate 30 rad/s or the height
    20 m (``info["termination"]`` says which); ``truncated`` at the scenario's duration.

    ## Info

    ``time``, ``state`` (true), ``output`` (true angles/height), ``reference``, ``tracking_error`` (true
    output - reference), ``disturbance`` (true w held over the next period); after a step also
    ``applied_input`` (saturated command, entering the input delay), ``delayed_input`` (what acted on the
    plant over the step), ``commanded_input``, ``saturated``.

    ## Arguments

    ``gym.make("uavgym/QuadrotorDelay-v0", scenario="paper-hover", reward=None, render_mode=None)``

    :param scenario: a scenario name, a custom one as ``module:attribute`` or ``file.py:attribute``,
        or a :class:`~uavgym.scenarios.quadrotor_delay.DelayScenario`
    :param reward: reward weights (:class:`TrackingReward`)
    :param render_mode: None or ``"rgb_array"`` (:meth:`render` draws :meth:`_scene`; see :mod:`uavgym.render`)

    ``reset(seed=None, options=None)`` takes no options: ``options`` must be None or an empty dict (anything
    else raises a ValueError naming it, before the env changes).
    """

    termination_reasons = TERMINATION_REASONS
    headline_metric = "rms"
    """The :meth:`episode_metrics` key the learned-vs-model-based comparison is about: steady-state RMS of the tracking-error norm (paper 002's attitude/altitude comparison)."""
    default_reward = DEFAULT_REWARD

    def __init__(self, scenario: str | DelayScenario = "paper-hover", reward: TrackingReward | None = None,
                 render_mode: str | None = None) -> None:
        self._check_render_mode(render_mode)
        self.scenario = get_scenario(scenario)
        self.params = self.scenario.plant
        self._use_batch(DelayBatch(self.scenario, 1, self._reward(reward)))

    def _scene(self, truth: Mapping[str, Any], last_input: np.ndarray) -> Scene:
        """The vehicle at its true angles and height, the reference angles and height in orange, the error
        per output (rad, m); ``siso`` draws its one axis as roll."""
        output, reference = np.atleast_1d(truth["output"]), np.atleast_1d(truth["reference"])
        progress = truth["time"] / self.scenario.duration
        if output.size == 1:
            return Scene(body="quadrotor", attitude=aerospace_rotation(output[0], 0.0, 0.0),
                         reference_attitude=aerospace_rotation(reference[0], 0.0, 0.0),
                         errors=np.atleast_1d(truth["tracking_error"]), progress=progress)
        return Scene(
            body="quadrotor",
            attitude=aerospace_rotation(*output[:3]),
            position=np.array([0.0, 0.0, output[3]]),
            reference_attitude=aerospace_rotation(*reference[:3]),
            reference_position=np.array([0.0, 0.0, reference[3]]),
            errors=truth["tracking_error"],
            progress=progress,
        )

    def episode_metrics(self, trajectory: dict[str, Any]) -> dict[str, float]:
        """Metrics of one recorded episode (:func:`uavgym.rollout.rollout`), SI units.

        - ``rms_<axis>_<unit>``: RMS tracking error of each axis over t >= ``steady_state_from``
          (``rms_phi_rad``, ``rms_theta_rad``, ``rms_psi_rad``, ``rms_z_m``; ``rms_y_rad`` for ``siso``)
        - ``rms``: RMS of the error vector's norm over the same window
        - ``max_abs_error``: the largest |error| of any axis over the whole run
        - ``saturation_pct``: :func:`~uavgym.metrics.saturation_occurrence` fraction, in %
        - ``diverged``: 1 if the episode was terminated
        """
        sc = self.scenario
        t, e = np.asarray(trajectory["time"]), np.asarray(trajectory["tracking_error"])
        out: dict[str, float] = {}
        ok = t[-1] >= sc.steady_state_from
        for i, name in enumerate(sc.plant.axis_names):
            unit = "m" if name == "z" else "rad"  # the height; every other axis is an angle
            out[f"rms_{name}_{unit}"] = metrics.steady_state_rms(t, e[:, i], sc.steady_state_from) if ok else float("inf")
        out["rms"] = metrics.steady_state_rms(t, e, sc.steady_state_from) if ok else float("inf")
        out["max_abs_error"] = float(np.max(np.abs(e)))
        out["saturation_pct"] = 100.0 * metrics.saturation_occurrence(trajectory["saturated"]).fraction
        out["diverged"] = float(trajectory["termination"] is not None)
        return out
