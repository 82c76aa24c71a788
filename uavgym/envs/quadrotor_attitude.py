"""``uavgym/QuadrotorAttitude-v0``: quadrotor attitude tracking under torque saturation (paper 000)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from uavgym import metrics
from uavgym.control import ControlSpec, Measurement
from uavgym.effects.disturbances import (
    SinusoidalDisturbanceState, StepDisturbanceState, SummedDisturbanceState, step_kernel_args, with_step,
)
from uavgym.effects.noise import MeasurementNoiseState
from uavgym.envs.base import BatchEnv, with_plant
from uavgym.envs.batch import Period, PlantBatch
from uavgym.plants import quadrotor_attitude as plant
from uavgym.render import Scene, aerospace_rotation
from uavgym.rewards import TrackingReward
from uavgym.scaling import fine_error
from uavgym.scenarios.quadrotor_attitude import AttitudeScenario, get_scenario

OBS_ANGLE = 0.5
"""Attitude scale of the observation (rad)."""
OBS_RATE = 2.0
"""Rate scale of the observation (rad/s)."""
OBS_ERROR = 0.05
"""Tracking-error scale of the observation (rad)."""
OBS_SIZE = 21
"""Length of the flat observation."""

EXPERT_ERROR = (0.0032, 0.00047, 0.00063)
"""The paper's expert's steady-state RMS error per axis (phi, theta, psi; rad) on ``randomized`` (t >= 5 s,
calibration seeds 500-504: ``python benchmarks/error_scales.py``): the reward's error scale and the scale
of the fine error in the observation."""

DEFAULT_REWARD = TrackingReward(error_scale=EXPERT_ERROR)
"""The attitude env's reward weights (:mod:`uavgym.rewards`; scale :data:`EXPERT_ERROR`, other weights the
defaults)."""

TERMINATION_REASONS = {
    1: "non-finite state (the simulation diverged)",
    2: f"attitude beyond |phi|, |theta| <= {plant.MAX_TILT} rad",
    3: f"body rate beyond {plant.MAX_RATE} rad/s",
}


class QuadrotorAttitudeBatch(PlantBatch):
    """N copies of the attitude plant in one scenario, stepped together (the batch-first core of the env).

    Holds the true state, the per-copy plant inertia and the scenario's disturbance (sinusoids plus a held-out
    step) and measurement noise; its control period is :func:`uavgym.kernels.quadrotor_attitude.step`.
    """

    scenario_type = AttitudeScenario
    termination_reasons = TERMINATION_REASONS
    default_reward = DEFAULT_REWARD
    state_size = 6
    drawn = ("x", "J")
    disturbance_channels = 3

    def control_spec(self) -> ControlSpec:
        params = self.scenario.plant
        limit = np.full(3, params.torque_limit)
        return ControlSpec(
            dt=self.dt, input_low=-limit, input_high=limit, model=params, input_names=("tau_x", "tau_y", "tau_z"),
            observe=self.observation, observation_size=OBS_SIZE,
        )

    def setup(self) -> None:
        sc, n = self.scenario, self.num_envs
        self.J = np.tile(sc.plant.J, (n, 1))
        self.disturbance = with_step(
            SinusoidalDisturbanceState(sc.disturbance, n) if sc.disturbance is not None else None, sc.step_disturbance, n,
        )
        self.noise = MeasurementNoiseState(sc.measurement_noise, n) if sc.measurement_noise is not None else None
        # the kernel's view of the disturbance: sinusoid parameters (N, 3, 3) and step heights (N, 3) with times
        parts = self.disturbance.parts if isinstance(self.disturbance, SummedDisturbanceState) else [self.disturbance]
        self._sinusoid = next((p for p in parts if isinstance(p, SinusoidalDisturbanceState)), None)
        self._step = next((p for p in parts if isinstance(p, StepDisturbanceState)), None)
        if self._sinusoid is not None and self._sinusoid.spec.channels != 3:
            raise ValueError(f"the attitude disturbance must have 3 channels (N m), got {self._sinusoid.spec.channels}")
        self._obs_scale = np.repeat([OBS_ANGLE, OBS_RATE, OBS_ANGLE, OBS_RATE, OBS_ERROR, sc.plant.torque_limit], 3)
        self._fine_scale = np.asarray(EXPERT_ERROR)
        # what the kernel reads of the disturbance (the sinusoids' placeholder for none is not read) and besides
        self._no_sinusoid = np.zeros((n, 3, 3))
        self._step_heights, step_time = step_kernel_args(self._step, n)
        self._shared = (
            self._sinusoid is not None, step_time, self._step is not None, self.dt, self.substeps,
            float(sc.plant.torque_limit), plant.MAX_TILT, plant.MAX_RATE, self._obs_scale, self._fine_scale,
        )

    def draw_copy(self, rng: np.random.Generator, row: int) -> None:
        """The initial state, then the inertia factor (the disturbance and noise draw after these)."""
        self.x[row] = self.scenario.sample_initial_state(rng)
        self.J[row] = self.scenario.plant.J * self.scenario.sample_inertia_scale(rng)

    def observation(self, m: Measurement) -> np.ndarray:
        """Normalised flat observation (N, 21) built from a measurement (see the env docstring)."""
        att = m.y[:, :3]
        ref, ref_rate = m.reference[:, 0], m.reference[:, 1]
        # [att, rate, ref, ref_rate, att - ref, last_input], each divided by its scale (one division)
        err = att - ref
        obs = np.concatenate([m.y, ref, ref_rate, err, m.last_input], axis=1) / self._obs_scale
        return np.concatenate([obs, fine_error(err, self._fine_scale)], axis=1).astype(np.float32)

    def truth(self, rows: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Hidden truth for metrics at the current time (of the copies ``rows`` only, if given)."""
        r = slice(None) if rows is None else np.asarray(rows, dtype=int)
        ref, x, t = self.reference(rows)[:, 0], self.x[r], self.t[r]
        return {
            "time": t.copy(), "attitude": x[:, :3].copy(), "rate": x[:, 3:].copy(), "reference": ref.copy(),
            "tracking_error": x[:, :3] - ref, "disturbance": self.disturbance_value(t, rows),
        }

    def period(self, command: np.ndarray, t0: np.ndarray) -> Period:
        """One control period through :func:`uavgym.kernels.quadrotor_attitude.step` (saturation, RK4,
        envelope, truth and the observation of the new state)."""
        n, sin = self.num_envs, self._sinusoid
        t, ref = self.t, self.reference()
        x_new, applied, err, d_now = np.empty((n, 6)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        sat_mask, code = np.empty((n, 3), dtype=bool), np.empty(n, dtype=np.int64)
        obs = np.empty((n, OBS_SIZE), dtype=np.float32)
        dist = sin.params if sin is not None else self._no_sinusoid
        self.run_kernel(
            _kernel_module().step,
            (self.x, command, self.J, dist, self._step_heights, t0, t, ref, x_new, applied, sat_mask, code, err, d_now,
             obs),
            self._shared,
        )
        info = {
            "time": t.copy(), "attitude": x_new[:, :3].copy(), "rate": x_new[:, 3:].copy(),
            "reference": ref[:, 0].copy(), "tracking_error": err, "disturbance": d_now,
        }
        return Period(x_new, applied, sat_mask, code, info, obs)


def _kernel_module():
    """:mod:`uavgym.kernels.quadrotor_attitude` (imported, and compiled, on the first step)."""
    global _KERNEL
    if _KERNEL is None:
        from uavgym.kernels import quadrotor_attitude

        _KERNEL = quadrotor_attitude
    return _KERNEL


_KERNEL = None


class QuadrotorAttitudeEnv(BatchEnv):
    """Quadrotor attitude tracking with input torque saturation and torque disturbances (paper 000).

    The plant is ``Theta_dot = W(Theta) omega``, ``J omega_dot = -omega x J omega + sat(tau) + d``
    (:mod:`uavgym.plants.quadrotor_attitude`). The task is to make the Euler angles follow the scenario's
    reference while external torques push the vehicle and the motors can give at most ``tau_bar`` per axis.

    ## Action space

    ``Box(-1, 1, (3,), float32)``: normalised body torques; ``tau = a * tau_bar`` (N m), tau_bar =
    ``params.torque_limit`` (0.8 N m by default, our choice, see :class:`AttitudeParams`). An action of
    +-1 is a saturated command. Actions outside [-1, 1], NaN/inf or of the wrong shape raise.

    ## Observation space

    ``Box(-inf, inf, (21,), float32)``, built only from what the vehicle measures (here, exact attitude
    and body rates) and the reference:

    | index | quantity | scale |
    |---|---|---|
    | 0-2 | measured phi, theta, psi | / 0.5 rad |
    | 3-5 | measured p, q, r | / 2 rad/s |
    | 6-8 | reference Theta_d | / 0.5 rad |
    | 9-11 | reference rate Theta_d_dot | / 2 rad/s |
    | 12-14 | tracking error Theta - Theta_d | / 0.05 rad |
    | 15-17 | torque applied over the last period | / tau_bar |
    | 18-20 | fine tracking error asinh((Theta - Theta_d) / s) | s = :data:`EXPERT_ERROR` (rad, per axis) |

    The fine error (:func:`uavgym.scaling.fine_error`) is about e / s near the expert's steady state and
    grows only logarithmically through the initial transient.

    Controllers get the same information in structured form through ``env.unwrapped.measurement``
    (:class:`uavgym.control.Measurement`, including the reference's second derivative).

    ## Reward

    The bounded two-scale reward of :mod:`uavgym.rewards` (:data:`DEFAULT_REWARD`) on the true error
    e = Theta - Theta_d (rad), per-axis scale s = :data:`EXPERT_ERROR`, effort E = mean((tau / tau_bar)^2)
    of the applied torque, S = fraction of saturated axes: with q = mean_i (e_i / s_i)^2,
    b(q) = q / (1 + q) and c = [b(q) + b(q / 100^2)] / 2, ``r = 1 - (c + 0.01 E + 0.1 S) / 1.11`` in [0, 1]
    on every step alive and ``r = -1`` on the step that terminates the episode, so ending early never pays.
    The fine term is 0.5 at the expert's steady-state error; the coarse one (100 s) keeps a slope through
    the transient.

    ## Starting state and scenarios

    Set by the scenario (:mod:`uavgym.scenarios.quadrotor_attitude`): ``paper`` (default), ``paper-step``,
    ``nominal``, ``randomized``.

    ## Episode end

    ``terminated`` when the state goes non-finite, |phi| or |theta| exceeds 1.2 rad, or a body rate exceeds
    30 rad/s; ``info["termination"]`` says which. ``truncated`` at the scenario's duration (20 s, 2000
    steps at the 10 ms control period; physics: RK4 at 5 ms with zero-order hold of the torque).

    ## Info

    ``time`` (s, after the step), ``attitude``, ``rate``, ``reference``, ``tracking_error`` (rad),
    ``disturbance`` (true d_tau, N m), ``applied_input`` (saturated torque held over the step, N m),
    ``commanded_input`` (N m), ``saturated`` (per-axis bool).

    ## Arguments

    ``gym.make("uavgym/QuadrotorAttitude-v0", scenario="paper", params=None, reward=None, render_mode=None)``

    :param scenario: a scenario name, a custom one as ``module:attribute`` or ``file.py:attribute``,
        or an :class:`AttitudeScenario`
    :param params: plant parameters (:class:`AttitudeParams`); the paper's J and our tau_bar by default
    :param reward: reward weights (:class:`TrackingReward`); :data:`DEFAULT_REWARD` if None
    :param render_mode: None or ``"rgb_array"`` (:meth:`render` draws :meth:`_scene`; see :mod:`uavgym.render`)

    ``reset(seed=None, options=None)`` takes no options: ``options`` must be None or an empty dict (anything
    else raises a ValueError naming it, before the env changes).
    """

    batch_type = QuadrotorAttitudeBatch
    headline_metric = "ss_rms_rad"
    """The :meth:`episode_metrics` key the learned-vs-model-based comparison is about: steady-state RMS attitude error (paper 000's comparison)."""

    def __init__(
        self,
        scenario: str | AttitudeScenario = "paper",
        params: plant.AttitudeParams | None = None,
        reward: TrackingReward | None = None,
        render_mode: str | None = None,
    ) -> None:
        super().__init__(with_plant(get_scenario(scenario), params, plant.AttitudeParams), reward, render_mode)

    def _scene(self, truth: Mapping[str, Any], last_input: np.ndarray) -> Scene:
        """The vehicle at its attitude, the reference attitude in orange, the error per axis (rad)."""
        return Scene(
            body="quadrotor",
            attitude=aerospace_rotation(*truth["attitude"]),
            reference_attitude=aerospace_rotation(*truth["reference"]),
            errors=truth["tracking_error"],
            progress=truth["time"] / self.scenario.duration,
        )

    def episode_metrics(self, trajectory: dict[str, Any]) -> dict[str, float]:
        """Paper 000's metrics of one recorded episode (:func:`uavgym.rollout.rollout`), in SI units.

        - ``settling_s``: :func:`~uavgym.metrics.settling_time` of the 3-axis error (band 0.02 rad), from
          the reference's start (t = 0, or the step time of ``paper-step``)
        - ``overshoot_roll_pct``: :func:`~uavgym.metrics.overshoot` of the roll error, scaled by the roll
          reference's amplitude, in %
        - ``saturation_pct`` / ``saturation_intervals``: :func:`~uavgym.metrics.saturation_occurrence`
        - ``ss_rms_rad`` / ``ss_rms_roll_rad``: :func:`~uavgym.metrics.steady_state_rms` of the 3-axis
          error and of roll alone, from the scenario's ``steady_state_from``
        - ``dist_est_rms_Nm``: RMS norm of the disturbance-estimation error over the same window (when the
          controller has an observer)
        - ``diverged``: 1 if the episode was terminated
        """
        sc = self.scenario
        t, e = trajectory["time"], trajectory["tracking_error"]
        t0 = getattr(sc.reference, "t_start", 0.0)
        sat = metrics.saturation_occurrence(trajectory["saturated"])
        out = {
            "settling_s": metrics.settling_time(t, e, t0=t0),
            "overshoot_roll_pct": 100.0 * metrics.overshoot(t, e[:, 0], float(sc.reference.scale()[0]), t0=t0),
            "saturation_pct": 100.0 * sat.fraction,
            "saturation_intervals": float(sat.intervals),
            "ss_rms_rad": metrics.steady_state_rms(t, e, sc.steady_state_from) if t[-1] >= sc.steady_state_from else float("inf"),
            "ss_rms_roll_rad": metrics.steady_state_rms(t, e[:, 0], sc.steady_state_from) if t[-1] >= sc.steady_state_from else float("inf"),
        }
        if "estimate" in trajectory and t[-1] >= sc.steady_state_from:
            err = metrics.estimation_error_rms(
                trajectory["estimate_time"], trajectory["estimate"], trajectory["disturbance"][:-1], sc.steady_state_from
            )
            out["dist_est_rms_Nm"] = float(np.linalg.norm(err))
        out["diverged"] = float(trajectory["termination"] is not None)
        return out
