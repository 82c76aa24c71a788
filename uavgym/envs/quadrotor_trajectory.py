"""``uavgym/QuadrotorTrajectory-v0``: quadrotor 6-DOF trajectory tracking under lumped disturbances (paper 003)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from uavgym import metrics
from uavgym.angles import wrap_angle
from uavgym.control import ControlSpec, Measurement
from uavgym.effects.disturbances import (
    PowerSinusoidSum, PowerSinusoidSumState, StepDisturbanceState, SummedDisturbanceState, with_step,
)
from uavgym.effects.noise import MeasurementNoiseState
from uavgym.envs.base import BatchEnv, with_plant
from uavgym.envs.batch import Period, PlantBatch
from uavgym.plants import quadrotor_trajectory as plant
from uavgym.references import RampSinusoid
from uavgym.render import Scene, euler_rotation
from uavgym.rewards import TrackingReward
from uavgym.scaling import fine_error
from uavgym.scenarios.quadrotor_trajectory import TrajectoryScenario, get_scenario

OBS_POSITION = 1.0
"""Position-error scale of the observation (m)."""
OBS_VELOCITY = 2.0
"""Velocity scale of the observation (m/s)."""
OBS_ANGLE = 0.5
"""Attitude scale of the observation (rad)."""
OBS_RATE = 5.0
"""Euler-rate scale of the observation (rad/s)."""
OBS_ACCELERATION = 5.0
"""Reference-acceleration scale of the observation (m/s^2)."""
OBS_SIZE = 26
"""Length of the flat observation."""

CONVERGENCE_BAND = 0.05
"""Position error (m, every axis) inside which the vehicle counts as converged (our choice, 1 % of the
paper's largest initial error, 5 % of the helix radius)."""

EXPERT_ERROR = (0.025, 0.030, 0.088, 0.0068)
"""The paper's expert's steady-state RMS error per axis (x, y, z in m, psi in rad) on ``randomized``
(t >= 6 s, calibration seeds 500-504: ``python benchmarks/error_scales.py``): the reward's error scale and
the scale of the fine error in the observation."""

DEFAULT_REWARD = TrackingReward(error_scale=EXPERT_ERROR)
"""The 6-DOF env's reward weights (:mod:`uavgym.rewards`; scale :data:`EXPERT_ERROR`): bounded per step, so
the paper's 5.4 m initial error costs at most one unit per step and crashing never pays."""

NO_DISTURBANCE = PowerSinusoidSum(amplitude=(0.0,), frequency=(0.0,), phase=(0.0,), power=(1,), channels=6)
"""What the step kernel is given (and does not read) for a scenario without a lumped disturbance."""

TERMINATION_REASONS = {
    1: "non-finite state (the simulation diverged)",
    2: f"attitude beyond |phi|, |theta| <= {plant.MAX_TILT} rad",
    3: f"Euler-angle rate beyond {plant.MAX_RATE} rad/s",
    4: f"position more than {plant.MAX_POSITION_ERROR} m from the reference",
}


class QuadrotorTrajectoryBatch(PlantBatch):
    """N copies of the 6-DOF plant in one scenario, stepped together (the batch-first core of the env).

    Holds the true state, the per-copy plant mass, inertia and reference parameters, and the scenario's
    lumped disturbance (plus a held-out step) and measurement noise; its control period is
    :func:`uavgym.kernels.quadrotor_trajectory.step` (the thrusts are clipped about the middle of their range,
    mapped onto U1..U4 by paper 003's rotor mapping and held over the period).
    """

    scenario_type = TrajectoryScenario
    termination_reasons = TERMINATION_REASONS
    default_reward = DEFAULT_REWARD
    state_size = 12
    drawn = ("x", "reference_params", "mass", "J")
    disturbance_channels = 6

    def control_spec(self) -> ControlSpec:
        p = self.scenario.plant
        return ControlSpec(
            dt=self.dt, input_low=np.full(4, p.thrust_min), input_high=np.full(4, p.thrust_max), model=p,
            input_names=("F1", "F2", "F3", "F4"), observe=self.observation, observation_size=OBS_SIZE,
        )

    def setup(self) -> None:
        sc, p, n = self.scenario, self.scenario.plant, self.num_envs
        self.mass = np.full(n, p.mass)
        self.J = np.tile(p.J, (n, 1))
        self.reference_params = np.tile(sc.reference.params(), (n, 1, 1))
        self.disturbance = with_step(
            PowerSinusoidSumState(sc.disturbance, n) if sc.disturbance is not None else None, sc.step_disturbance, n,
        )
        self.noise = MeasurementNoiseState(sc.measurement_noise, n) if sc.measurement_noise is not None else None
        # the kernel's view of the disturbance: the power-sinusoid sum's parameters and terms, the step's heights
        parts = self.disturbance.parts if isinstance(self.disturbance, SummedDisturbanceState) else [self.disturbance]
        self._sum = next((q for q in parts if isinstance(q, PowerSinusoidSumState)), None)
        self._step = next((q for q in parts if isinstance(q, StepDisturbanceState)), None)
        self._terms = (self._sum.spec if self._sum is not None else NO_DISTURBANCE).kernel_terms()
        self._no_disturbance = np.zeros((n, 3, 6))
        self._obs_scale = np.repeat(
            [OBS_POSITION, OBS_VELOCITY, OBS_ANGLE, OBS_ANGLE, OBS_RATE, OBS_VELOCITY, OBS_ACCELERATION], [3, 3, 2, 1, 3, 3, 3]
        )
        self._fine_scale = np.asarray(EXPERT_ERROR)

    def draw_copy(self, rng: np.random.Generator, row: int) -> None:
        """Initial state, reference, mass and inertia factors (the disturbance and noise draw after these)."""
        p = self.scenario.plant
        self.x[row] = self.scenario.sample_initial_state(rng)
        self.reference_params[row] = self.scenario.sample_reference(rng)
        mass_factor, inertia_factor = self.scenario.sample_model_scale(rng)
        self.mass[row], self.J[row] = p.mass * mass_factor, p.J * inertia_factor

    def reference_rows(self, rows: np.ndarray | slice) -> np.ndarray:
        """[x_d, y_d, z_d, psi_d] and their first two derivatives (n, 3, 4) of copies ``rows``."""
        return RampSinusoid.evaluate(self.t[rows], self.reference_params[rows])

    def observation(self, m: Measurement) -> np.ndarray:
        """Normalised flat observation (N, 26) built from a measurement (see the env docstring)."""
        y, ref = m.y, m.reference
        e_pos = y[:, 0:3] - ref[:, 0, 0:3]
        e_vel = y[:, 6:9] - ref[:, 1, 0:3]
        e_yaw = wrap_angle(y[:, 5] - ref[:, 0, 3])[:, None]
        obs = np.concatenate(
            [
                e_pos / OBS_POSITION,
                e_vel / OBS_VELOCITY,
                y[:, 3:5] / OBS_ANGLE,
                e_yaw / OBS_ANGLE,
                y[:, 9:12] / OBS_RATE,
                ref[:, 1, 0:3] / OBS_VELOCITY,
                ref[:, 2, 0:3] / OBS_ACCELERATION,
                (m.last_input - self.input_center) / self.input_half,
                fine_error(np.concatenate([e_pos, e_yaw], axis=1), self._fine_scale),
            ],
            axis=1,
        )
        return obs.astype(np.float32)

    def tracking_error(self, x: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """[e_x, e_y, e_z, e_psi] (N, 4): position minus reference (m), yaw error wrapped onto [-pi, pi)."""
        e = x[:, [0, 1, 2, 5]] - ref[:, 0]
        e[:, 3] = wrap_angle(e[:, 3])
        return e

    def truth(self, rows: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Hidden truth for metrics at the current time (of the copies ``rows`` only, if given)."""
        r = slice(None) if rows is None else np.asarray(rows, dtype=int)
        t, x, ref = self.t[r], self.x[r], self.reference(rows)
        return {
            "time": t.copy(), "position": x[:, 0:3].copy(), "attitude": x[:, 3:6].copy(), "velocity": x[:, 6:9].copy(),
            "euler_rate": x[:, 9:12].copy(), "reference": ref[:, 0].copy(), "tracking_error": self.tracking_error(x, ref),
            "disturbance": self.disturbance_value(t, rows),
        }

    def period(self, command: np.ndarray, t0: np.ndarray) -> Period:
        """One control period through :func:`uavgym.kernels.quadrotor_trajectory.step` (saturation, rotor mapping,
        RK4, envelope, truth, the applied U1..U4 as ``body_input``, and the observation of the new state)."""
        from uavgym.kernels import quadrotor_trajectory as kernel

        n, p, dist, step = self.num_envs, self.scenario.plant, self._sum, self._step
        x_new, applied, body, err, d_now = (np.empty((n, k)) for k in (12, 4, 4, 4, 6))
        sat_mask, code = np.empty((n, 4), dtype=bool), np.empty(n, dtype=np.int64)
        ref, obs = np.empty((n, 3, 4)), np.empty((n, OBS_SIZE), dtype=np.float32)
        heights, times = (step.params, step.time) if step is not None else (err, self._fine_scale)  # not read then
        self.run_kernel(
            kernel.step,
            (self.x, command, self.mass, self.J, dist.params if dist is not None else self._no_disturbance, heights,
             t0, self.t, self.reference_params, x_new, applied, sat_mask, body, code, ref, err, d_now, obs),
            (self.input_center, self.input_half, float(p.arm_length), float(p.drag_coefficient), float(p.gravity),
             dist is not None, times, step is not None, *self._terms, self.dt, self.substeps,
             plant.MAX_TILT, plant.MAX_RATE, plant.MAX_POSITION_ERROR, self._obs_scale, self._fine_scale),
        )
        info = {
            "time": self.t.copy(), "position": x_new[:, 0:3].copy(), "attitude": x_new[:, 3:6].copy(),
            "velocity": x_new[:, 6:9].copy(), "euler_rate": x_new[:, 9:12].copy(), "reference": ref[:, 0].copy(),
            "tracking_error": err, "disturbance": d_now, "body_input": body,
        }
        return Period(x_new, applied, sat_mask, code, info, obs)


class QuadrotorTrajectoryEnv(BatchEnv):
    """Quadrotor 6-DOF trajectory tracking with rotor-thrust limits and lumped disturbances (paper 003).

    The plant is paper 003's Newton-Euler model (:mod:`uavgym.plants.quadrotor_trajectory`): translational
    accelerations from the total thrust U1 and the attitude, Euler-angle accelerations from U2..U4 with the
    gyroscopic coupling terms, lumped disturbances d1..d6 on every channel. The task is to follow the
    scenario's position-and-yaw reference with four rotor thrusts.

    ## Action space

    ``Box(-1, 1, (4,), float32)``: normalised rotor thrusts F1..F4; ``F = thrust_min + (a + 1) / 2 *
    (thrust_max - thrust_min)``, i.e. -1 is a stopped rotor and +1 full thrust (10 N by default, our
    choice, see :class:`~uavgym.plants.quadrotor_trajectory.QuadrotorParams`); hover is a = -0.02. Actions
    outside [-1, 1], NaN/inf or of the wrong shape raise.

    ## Observation space

    ``Box(-inf, inf, (26,), float32)``, built only from what the vehicle measures (here, the exact state)
    and the reference:

    | index | quantity | scale |
    |---|---|---|
    | 0-2 | position error p - p_d | / 1 m |
    | 3-5 | velocity error v - v_d | / 2 m/s |
    | 6-7 | measured phi, theta | / 0.5 rad |
    | 8 | yaw error psi - psi_d, wrapped onto [-pi, pi) | / 0.5 rad |
    | 9-11 | measured Euler rates | / 5 rad/s |
    | 12-14 | reference velocity v_d | / 2 m/s |
    | 15-17 | reference acceleration a_d | / 5 m/s^2 |
    | 18-21 | thrusts applied over the last period, normalised like the action | |
    | 22-25 | fine error asinh(e / s) of [e_x, e_y, e_z, e_psi] | s = :data:`EXPERT_ERROR` (m, rad, per axis) |

    Controllers get the same information in structured form through ``env.unwrapped.measurement``
    (:class:`uavgym.control.Measurement`: ``y`` is the 12-entry state, ``reference`` is
    [x_d, y_d, z_d, psi_d] with two derivatives).

    ## Reward

    The bounded two-scale reward of :mod:`uavgym.rewards` (:data:`DEFAULT_REWARD`) on the true error
    e = [e_x, e_y, e_z, e_psi] (m, rad; yaw wrapped), per-axis scale s = :data:`EXPERT_ERROR`, effort
    E = mean(a_applied^2) (applied thrusts normalised like the action), S = fraction of saturated rotors:
    with q = mean_i (e_i / s_i)^2, b(q) = q / (1 + q) and c = [b(q) + b(q / 100^2)] / 2,
    ``r = 1 - (c + 0.01 E + 0.1 S) / 1.11`` in [0, 1] on every step alive and ``r = -1`` on the step that
    terminates the episode, so ending early never pays.

    ## Starting state and scenarios

    Set by the scenario (:mod:`uavgym.scenarios.quadrotor_trajectory`): ``paper`` (default), ``paper-nominal``,
    ``randomized``.

    ## Episode end

    ``terminated`` when the state goes non-finite, |phi| or |theta| exceeds 1.2 rad, an Euler rate exceeds
    50 rad/s, or the position is more than 20 m from the reference; ``info["termination"]`` says which.
    ``truncated`` at the scenario's duration (20 s, 4000 steps at the 5 ms control period; physics: one RK4 step
    per period with zero-order hold of the thrusts).

    ## Info

    ``time`` (s, after the step), ``position``, ``attitude``, ``velocity``, ``euler_rate``, ``reference``
    ([x_d, y_d, z_d, psi_d]), ``tracking_error`` ([e_x, e_y, e_z, e_psi], m and rad), ``disturbance``
    (true d1..d6), ``applied_input`` (saturated thrusts held over the step, N), ``commanded_input`` (N),
    ``saturated`` (per-rotor bool), ``body_input`` (applied U1..U4).

    ## Arguments

    ``gym.make("uavgym/QuadrotorTrajectory-v0", scenario="paper", params=None, reward=None, render_mode=None)``

    :param scenario: a scenario name, a custom one as ``module:attribute`` or ``file.py:attribute``,
        or a :class:`TrajectoryScenario`
    :param params: plant parameters (:class:`QuadrotorParams`); the paper's and our thrust limits by default
    :param reward: reward weights (:class:`TrackingReward`); :data:`DEFAULT_REWARD` by default
    :param render_mode: None or ``"rgb_array"`` (:meth:`render` draws :meth:`_scene`; see :mod:`uavgym.render`)

    ``reset(seed=None, options=None)`` takes no options: ``options`` must be None or an empty dict (anything
    else raises a ValueError naming it, before the env changes).
    """

    batch_type = QuadrotorTrajectoryBatch
    headline_metric = "sdte_m"
    """The :meth:`episode_metrics` key the learned-vs-model-based comparison is about: steady-state SDTE of the position (paper 003's Table 1)."""

    def __init__(
        self,
        scenario: str | TrajectoryScenario = "paper",
        params: plant.QuadrotorParams | None = None,
        reward: TrackingReward | None = None,
        render_mode: str | None = None,
    ) -> None:
        super().__init__(with_plant(get_scenario(scenario), params, plant.QuadrotorParams), reward, render_mode)

    def _scene(self, truth: Mapping[str, Any], last_input: np.ndarray) -> Scene:
        """The vehicle at its position and attitude (z up); in orange the reference position and a level
        vehicle there at the reference yaw; the errors e_x, e_y, e_z (m) and e_psi (rad)."""
        reference = truth["reference"]
        return Scene(
            body="quadrotor",
            attitude=euler_rotation(*truth["attitude"]),
            position=truth["position"],
            reference_attitude=euler_rotation(0.0, 0.0, reference[3]),
            reference_position=reference[:3],
            errors=truth["tracking_error"],
            progress=truth["time"] / self.scenario.duration,
        )

    def episode_metrics(self, trajectory: dict[str, Any]) -> dict[str, float]:
        """Paper 003's metrics of one recorded episode (:func:`uavgym.rollout.rollout`), in SI units.

        - ``rmse_x_m``, ``rmse_y_m``, ``rmse_z_m``, ``rmse_psi_rad``: :func:`~uavgym.metrics.rmse_per_axis`
          over t >= the scenario's ``steady_state_from`` (paper 003's RMSE_i; the window is our reading)
        - ``sdte_m``: :func:`~uavgym.metrics.sdte` of the position errors over the same window
        - ``settling_s``: :func:`~uavgym.metrics.settling_time` of the 3 position errors, band
          :data:`CONVERGENCE_BAND` (0.05 m)
        - ``overshoot_pct``: the largest :func:`~uavgym.metrics.overshoot` of the x, y, z errors, each
          scaled by its own initial error (axes that start inside the band are skipped), in %
        - ``saturation_pct``: :func:`~uavgym.metrics.saturation_occurrence` of the rotor thrusts
        - ``diverged``: 1 if the episode was terminated (the windowed metrics are then inf)
        """
        sc = self.scenario
        t, e = np.asarray(trajectory["time"]), np.asarray(trajectory["tracking_error"])
        sat = metrics.saturation_occurrence(trajectory["saturated"])
        out: dict[str, float] = {}
        window = t >= sc.steady_state_from
        if trajectory["termination"] is None and np.any(window):
            rmse = metrics.rmse_per_axis(e[window])
            out.update(rmse_x_m=rmse[0], rmse_y_m=rmse[1], rmse_z_m=rmse[2], rmse_psi_rad=rmse[3],
                       sdte_m=metrics.sdte(e[window, :3]))
        else:
            out.update({k: float("inf") for k in ("rmse_x_m", "rmse_y_m", "rmse_z_m", "rmse_psi_rad", "sdte_m")})
        out["settling_s"] = metrics.settling_time(t, e[:, :3], band=CONVERGENCE_BAND)
        out["overshoot_pct"] = 100.0 * position_overshoot(t, e[:, :3])
        out["saturation_pct"] = 100.0 * sat.fraction
        out["diverged"] = float(trajectory["termination"] is not None)
        return {k: float(v) for k, v in out.items()}


def position_overshoot(t: np.ndarray, e: np.ndarray, band: float = CONVERGENCE_BAND) -> float:
    """max over the axes of :func:`uavgym.metrics.overshoot` of e_i with scale |e_i(0)|, for the axes whose
    initial error is at least ``band`` (a fraction; 0 if none is)."""
    values = [metrics.overshoot(t, e[:, i], abs(float(e[0, i])), band=band)
              for i in range(e.shape[1]) if abs(e[0, i]) >= band]
    return max(values, default=0.0)
