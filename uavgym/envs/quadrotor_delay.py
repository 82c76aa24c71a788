"""``uavgym/QuadrotorDelay-v0``: quadrotor (or one axis of it) with input and measurement delays (paper 002)."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from uavgym import metrics
from uavgym.control import ControlSpec, Measurement
from uavgym.effects.delay import TimeDelayState
from uavgym.effects.disturbances import (
    FilteredWhiteNoiseState, StepDisturbanceState, SummedDisturbanceState, with_step,
)
from uavgym.effects.noise import MeasurementNoiseState
from uavgym.effects.saturation import saturate_about
from uavgym.envs.base import BatchEnv
from uavgym.envs.batch import Period, PlantBatch
from uavgym.integrators import integrate_zoh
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


class QuadrotorDelayBatch(PlantBatch):
    """N copies of a paper-002 plant with delays in one scenario, stepped together (the env's batch-first core).

    Per control period: the command is saturated (:func:`uavgym.effects.saturation.saturate_about`, around the
    middle of each input's range), fed into the input delay line, and the input that comes out (the one
    applied h1 earlier) drives the plant, held over the period with the disturbance (gusts plus load steps)
    sampled at the period's start (zero-order hold of both); RK4 sub-steps integrate the plant (the
    quadrotor's through :func:`uavgym.kernels.quadrotor_delay.integrate_quadrotor`). The new state goes into
    the measurement delay line; what comes out is the measurement. Before t = 0 the plant was at rest at x(0)
    under the trim input (hover thrust), which fills both lines at reset.
    """

    scenario_type = DelayScenario
    termination_reasons = TERMINATION_REASONS
    default_reward = DEFAULT_REWARD
    drawn = ("x", "gain_scale")

    @property
    def state_size(self) -> int:
        return len(self.scenario.plant.state_names)

    def control_spec(self) -> ControlSpec:
        p, m = self.scenario.plant, self.scenario.channels
        return ControlSpec(
            dt=self.dt, input_low=p.input_low.copy(), input_high=p.input_high.copy(), model=self.scenario.model(),
            input_names=tuple(p.input_names), observe=self.observation, observation_size=self.state_size + 4 * m,
        )

    def setup(self) -> None:
        sc, p, n = self.scenario, self.scenario.plant, self.num_envs
        self.quadrotor = isinstance(p, plant.QuadrotorParams)
        self.input_trim = self.input_rest = p.trim
        self.position_index = np.asarray(p.position_index)
        state_scale = p.obs_scale()
        self._obs_scale = np.concatenate([state_scale, state_scale[self.position_index], np.full(sc.channels, OBS_ERROR)])
        self.delay = TimeDelayState(sc.delay, n, self.dt, sc.channels, p.state_axis)
        self.y = np.zeros((n, self.state_size))
        self.gain_scale = np.ones((n, sc.channels))
        gust = FilteredWhiteNoiseState(sc.gust, n, self.dt) if sc.gust is not None else None
        load = with_step(StepDisturbanceState(sc.load, n) if sc.load is not None else None, sc.step_disturbance, n)
        parts = [e for e in (gust, load) if e is not None]
        self.disturbance = SummedDisturbanceState(parts) if parts else None
        self.noise = MeasurementNoiseState(sc.measurement_noise, n) if sc.measurement_noise is not None else None
        if self.quadrotor:
            self.envelope = ((slice(0, 2), plant.MAX_TILT), (slice(3, 6), plant.MAX_RATE), (slice(6, 7), plant.MAX_ALTITUDE))
        else:
            self.envelope = ((slice(0, 1), plant.MAX_TILT), (slice(1, 2), plant.MAX_RATE))

    def draw_copy(self, rng: np.random.Generator, row: int) -> None:
        """Initial state and plant-gain factor (then the delays, gusts, load steps and noise draw theirs)."""
        self.x[row] = self.scenario.sample_initial_state(rng)
        self.gain_scale[row] = self.scenario.sample_gain_scale(rng)

    def draw(self, rngs: Sequence[np.random.Generator], rows: np.ndarray) -> None:
        """The copies' draws, then their delays, with both lines filled with the rest before t = 0."""
        super().draw(rngs, rows)
        self.delay.reset(rngs, rows, self.input_rest, self.x[rows])
        self.y = self.y.copy()  # the measurement line returned the old array
        self.y[rows] = self.x[rows]

    def _held_disturbance(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """True w (N, m) held over the period that starts at ``t`` (input units; acceleration for (35)); of
        copies ``rows`` only, ``t`` their times, if given."""
        w = np.zeros((t.shape[0], self.scenario.channels))
        return w if self.disturbance is None else w + self.disturbance.value(t, rows)

    def output(self, rows: np.ndarray | slice) -> np.ndarray:
        """The state measured h2 late, y(t) = x(t - h2) (1)."""
        return self.y[rows].copy()

    def observation(self, m: Measurement) -> np.ndarray:
        """Normalised flat observation (N, n + 4 m) built from a measurement (see the env docstring)."""
        ref = m.reference[:, 0]
        err = m.y[:, self.position_index] - ref
        scaled = np.concatenate([m.y, ref, err], axis=1) / self._obs_scale
        u = self.spec.normalize(m.last_input)
        return np.concatenate([scaled, u, fine_error(err, EXPERT_ERROR)], axis=1).astype(np.float32)

    def truth(self, rows: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Hidden truth for metrics at the current time (of the copies ``rows`` only, if given)."""
        r = slice(None) if rows is None else np.asarray(rows, dtype=int)
        ref, x = self.reference(rows)[:, 0], self.x[r]
        out = x[:, self.position_index]
        return {
            "time": self.t[r].copy(), "state": x.copy(), "output": out, "reference": ref.copy(), "tracking_error": out - ref,
            "disturbance": self._held_disturbance(self.t[r], None if rows is None else r),
        }

    def period(self, command: np.ndarray, t0: np.ndarray) -> Period:
        """Saturate, delay the input (``delayed_input``: the input that acted over the period, u(t - h1)),
        integrate with it and the disturbance held, delay the state into the measurement, check the envelope."""
        applied, saturated = saturate_about(command, self.input_center, self.input_half)
        lines = self.delay
        lines.input_line.feed(applied)
        acting = lines.input_line.value(t0)
        x_new = self._integrate(acting, self._held_disturbance(t0))
        lines.output_line.feed(x_new)
        self.y = lines.output_line.value(self.t)
        lines.advance()
        return Period(x_new, applied, saturated, self.termination_code(x_new), extra={"delayed_input": acting})

    def _integrate(self, acting: np.ndarray, w: np.ndarray) -> np.ndarray:
        p = self.scenario.plant
        with np.errstate(all="ignore"):
            if self.quadrotor:
                from uavgym.kernels import quadrotor_delay as kernel

                out = np.empty_like(self.x)
                self.run_kernel(kernel.integrate_quadrotor, (
                    self.x, np.ascontiguousarray(acting), np.ascontiguousarray(w, dtype=float),
                    np.ascontiguousarray(p.I / self.gain_scale[:, :3]), np.ascontiguousarray(p.mass / self.gain_scale[:, 3]),
                    p.rotor_inertia * plant.rotor_speed_sum(acting, p), out,
                ), (self.dt, self.substeps))
                return out
            b = p.b * self.gain_scale
            return integrate_zoh(lambda x, tau: plant.double_integrator_derivatives(x, acting, w, b), self.x, self.dt,
                                 self.substeps)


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

    batch_type = QuadrotorDelayBatch
    headline_metric = "rms"
    """The :meth:`episode_metrics` key the learned-vs-model-based comparison is about: steady-state RMS of the tracking-error norm (paper 002's attitude/altitude comparison)."""

    def __init__(self, scenario: str | DelayScenario = "paper-hover", reward: TrackingReward | None = None,
                 render_mode: str | None = None) -> None:
        super().__init__(get_scenario(scenario), reward, render_mode)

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
