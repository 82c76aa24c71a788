"""``uavgym/QuadrotorTrajectory-v0``: quadrotor 6-DOF trajectory tracking under lumped disturbances (paper 003)."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from uavgym import kernels, metrics
from uavgym.control import ControlSpec, Measurement
from uavgym.envs.base import BatchEnv, KeptObservation
from uavgym.effects.disturbances import PowerSinusoidSumState, with_step
from uavgym.effects.noise import MeasurementNoiseState
from uavgym.effects.saturation import saturate_about
from uavgym.angles import wrap_angle
from uavgym.integrators import integrate_zoh, substeps_for
from uavgym.plants import quadrotor_6dof as plant
from uavgym.references import RampSinusoid
from uavgym.render import Scene, euler_rotation
from uavgym.rewards import TrackingReward
from uavgym.scaling import fine_error
from uavgym.scenarios.quadrotor_6dof import TrajectoryScenario, get_scenario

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

TERMINATION_REASONS = {
    1: "non-finite state (the simulation diverged)",
    2: f"attitude beyond |phi|, |theta| <= {plant.MAX_TILT} rad",
    3: f"Euler-angle rate beyond {plant.MAX_RATE} rad/s",
    4: f"position more than {plant.MAX_POSITION_ERROR} m from the reference",
}


class TrajectoryBatch(KeptObservation):
    """N copies of the 6-DOF plant in one scenario, stepped together (the batch-first core of the env).

    Holds the true state, the per-copy plant mass, inertia, reference and disturbance parameters, and the
    time; turns rotor-thrust commands into the next state, the reward and the truth for metrics. Same
    interface as :class:`uavgym.envs.quadrotor_attitude.AttitudeBatch`.
    """

    def __init__(
        self,
        scenario: TrajectoryScenario,
        params: plant.QuadrotorParams,
        num_envs: int,
        reward: TrackingReward,
    ) -> None:
        self.scenario = scenario
        self.params = params
        self.num_envs = num_envs
        self.reward_weights = reward
        self.substeps = substeps_for(scenario.control_period, scenario.physics_step)
        self.dt = scenario.control_period
        lo, hi = np.full(4, params.thrust_min), np.full(4, params.thrust_max)
        self.thrust_center = 0.5 * (lo + hi)
        self.thrust_half = 0.5 * (hi - lo)
        self.spec = ControlSpec(
            dt=self.dt,
            input_low=lo,
            input_high=hi,
            model=params,
            input_names=("F1", "F2", "F3", "F4"),
            observe=self.observation,
            observation_size=OBS_SIZE,
        )
        self.x = np.zeros((num_envs, 12))
        self.t = np.zeros(num_envs)
        self.step_count = np.zeros(num_envs, dtype=np.int64)
        self.last_input = np.zeros((num_envs, 4))
        self.first = np.ones(num_envs, dtype=bool)
        self.mass = np.full(num_envs, params.mass)
        self.J = np.tile(params.J, (num_envs, 1))
        self.reference_params = np.tile(scenario.reference.params(), (num_envs, 1, 1))
        self.disturbance = with_step(
            PowerSinusoidSumState(scenario.disturbance, num_envs) if scenario.disturbance is not None else None,
            scenario.step_disturbance, num_envs,
        )
        self.noise = (MeasurementNoiseState(scenario.measurement_noise, num_envs)
                      if scenario.measurement_noise is not None else None)
        self.keeps_observation = self.noise is None
        # Performance internals (none changes a result):
        # - a scenario that draws nothing at reset starts every copy from the same values (set without a loop);
        # - the observation of the current measurement is kept once computed (by the step kernel).
        self._fixed_start = _starts_fixed(scenario, params, self.disturbance)
        self._obs_scale = np.repeat(
            [OBS_POSITION, OBS_VELOCITY, OBS_ANGLE, OBS_ANGLE, OBS_RATE, OBS_VELOCITY, OBS_ACCELERATION], [3, 3, 2, 1, 3, 3, 3]
        )
        self._fine_scale = np.asarray(EXPERT_ERROR)
        self._no_disturbance = np.zeros((num_envs, 3, 6))
        #: step with the compiled twin of :meth:`step` (:func:`uavgym.kernels.quadrotor_6dof.step`): same
        #: arithmetic, one loop over the copies (its disturbance is D alone: no step). False: the numpy code
        #: below (the specification).
        self.use_kernel = kernels.enabled() and scenario.step_disturbance is None

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """Start new episodes in copies ``rows``, copy ``rows[j]`` drawing from ``rngs[j]``.

        Draw order per copy (fixed, so seeds reproduce): initial state, reference, mass and inertia
        factors, disturbance, measurement noise.
        """
        if self._fixed_start is not None:
            # the scenario draws nothing: every copy starts from the values the draws below give
            rows = np.asarray(rows, dtype=int)
            x0, ref0, m0, J0, d0 = self._fixed_start
            self.x[rows], self.reference_params[rows], self.mass[rows], self.J[rows] = x0, ref0, m0, J0
            if self.disturbance is not None:
                self.disturbance.params[rows] = d0
        else:
            for rng, row in zip(rngs, rows):
                self.x[row] = self.scenario.sample_initial_state(rng)
                self.reference_params[row] = self.scenario.sample_reference(rng)
                mass_factor, inertia_factor = self.scenario.sample_model_scale(rng)
                self.mass[row] = self.params.mass * mass_factor
                self.J[row] = self.params.J * inertia_factor
            if self.disturbance is not None:
                self.disturbance.reset(rngs, rows)
        if self.noise is not None:
            self.noise.reset(rngs, rows)
        rows = np.asarray(rows, dtype=int)
        self.t[rows] = 0.0
        self.step_count[rows] = 0
        self.last_input = self.last_input.copy()  # the last step's info holds the old array
        self.last_input[rows] = 0.0
        self.first[rows] = True
        if self._obs_key is self.t and rows.size:  # refresh the kept observation of the reset copies only
            self._obs_now = self._obs_now.copy()  # the last step returned the old array
            sub = Measurement(
                t=self.t[rows],
                y=self.x[rows],
                reference=RampSinusoid.evaluate(self.t[rows], self.reference_params[rows]),
                last_input=self.last_input[rows],
                first=self.first[rows],
            )
            self._obs_now[rows] = self.observation(sub)

    def disturbance_at(self, t: np.ndarray) -> np.ndarray:
        """True d1..d6 (N, 6) at times t (N,)."""
        if self.disturbance is None:
            return np.zeros((self.num_envs, 6))
        return self.disturbance(t)

    def reference_at(self, t: np.ndarray) -> np.ndarray:
        """[x_d, y_d, z_d, psi_d] and their first two derivatives, (N, 3, 4)."""
        return RampSinusoid.evaluate(t, self.reference_params)

    def measurement(self) -> Measurement:
        """What the vehicle measures now: the 12-entry state, exact or with the scenario's
        ``measurement_noise`` (:class:`~uavgym.effects.noise.MeasurementNoiseState`, one sample per step)."""
        y = self.x.copy()
        if self.noise is not None:
            y += self.noise.at(self.step_count)
        return Measurement(
            t=self.t.copy(),
            y=y,
            reference=self.reference_at(self.t),
            last_input=self.last_input.copy(),
            first=self.first.copy(),
        )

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
                (m.last_input - self.thrust_center) / self.thrust_half,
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
        if rows is not None:
            return self._truth_rows(np.asarray(rows, dtype=int))
        ref = self.reference_at(self.t)
        return {
            "time": self.t.copy(),
            "position": self.x[:, 0:3].copy(),
            "attitude": self.x[:, 3:6].copy(),
            "velocity": self.x[:, 6:9].copy(),
            "euler_rate": self.x[:, 9:12].copy(),
            "reference": ref[:, 0].copy(),
            "tracking_error": self.tracking_error(self.x, ref),
            "disturbance": self.disturbance_at(self.t),
        }

    def _truth_rows(self, rows: np.ndarray) -> dict[str, np.ndarray]:
        """``truth()`` restricted to ``rows``, computed for those copies only (the same arithmetic)."""
        t, x = self.t[rows], self.x[rows]
        ref = RampSinusoid.evaluate(t, self.reference_params[rows])
        if self.disturbance is None:
            d = np.zeros((rows.size, 6))
        elif type(self.disturbance) is PowerSinusoidSumState:  # its __call__ on the rows' parameters
            d = self.disturbance.spec.evaluate(t, self.disturbance.params[rows])
        else:
            d = self.disturbance_at(self.t)[rows]
        return {
            "time": t,
            "position": x[:, 0:3],
            "attitude": x[:, 3:6],
            "velocity": x[:, 6:9],
            "euler_rate": x[:, 9:12],
            "reference": ref[:, 0],
            "tracking_error": self.tracking_error(x, ref),
            "disturbance": d,
        }

    def step(self, command: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Apply rotor-thrust commands F1..F4 (N, 4) in N for one control period.

        The thrusts are clipped to [thrust_min, thrust_max] with :func:`uavgym.effects.saturation.saturate_about`
        about the middle of the range, mapped onto U1..U4 (paper 003's rotor mapping) and held over the
        period.

        :return: reward (N,), termination code (N,) (0 = running, else a key of ``TERMINATION_REASONS``),
            truncated (N,), and the truth after the step plus the applied/commanded thrusts, saturation
            and the applied U1..U4.

        The numpy code below is the specification. With :attr:`use_kernel` its compiled twin
        :func:`uavgym.kernels.quadrotor_6dof.step` runs instead: a change here must be made there too
        (``tests/test_kernels_other_plants.py`` compares the two).
        """
        if self.use_kernel:
            return self._step_kernel(command)
        p = self.params
        applied, sat_mask = saturate_about(command, self.thrust_center, self.thrust_half)
        body = plant.thrusts_to_inputs(applied, p.arm_length, p.drag_coefficient)
        t0 = self.t.copy()
        mass, J, g = self.mass, self.J, p.gravity

        def f(x: np.ndarray, tau: float) -> np.ndarray:
            return plant.derivatives(x, body, self.disturbance_at(t0 + tau), mass, J, g)

        with np.errstate(all="ignore"):
            x_new = integrate_zoh(f, self.x, self.dt, self.substeps)
        self.step_count += 1
        self.t = self.step_count * self.dt
        self.x = x_new
        self.last_input = applied
        self.first[:] = False

        code = np.zeros(self.num_envs, dtype=np.int64)
        finite = np.all(np.isfinite(x_new), axis=1)
        code[~finite] = 1
        with np.errstate(all="ignore"):
            tilt = np.any(np.abs(np.nan_to_num(x_new[:, 3:5], nan=np.inf)) > plant.MAX_TILT, axis=1)
            fast = np.any(np.abs(np.nan_to_num(x_new[:, 9:12], nan=np.inf)) > plant.MAX_RATE, axis=1)
            info = self.truth()
            far = ~(np.linalg.norm(info["tracking_error"][:, :3], axis=1) <= plant.MAX_POSITION_ERROR)
        code[finite & tilt] = 2
        code[finite & ~tilt & fast] = 3
        code[finite & ~tilt & ~fast & far] = 4
        truncated = self.step_count >= self.scenario.num_steps

        normalized = (applied - self.thrust_center) / self.thrust_half
        reward = self.reward_weights(info["tracking_error"], (normalized * normalized).sum(axis=1) / 4.0, sat_mask, code)
        info.update(applied_input=applied, commanded_input=command.copy(), saturated=sat_mask, body_input=body)
        return reward, code, truncated, info

    def _step_kernel(self, command: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """:meth:`step` through its compiled twin (and the observation of the new measurement with it)."""
        from uavgym.kernels import quadrotor_6dof as kernel

        n, p, dist = self.num_envs, self.params, self.disturbance
        command = np.ascontiguousarray(command, dtype=float)
        if command.shape != (n, 4):
            raise ValueError(f"command must have shape {(n, 4)}, got {command.shape}")
        spec = dist.spec if dist is not None else None
        terms = _disturbance_terms(spec)
        t0 = self.t
        self.step_count += 1
        self.t = self.step_count * self.dt
        x_new, applied, body, err, d_now = (np.empty((n, k)) for k in (12, 4, 4, 4, 6))
        sat_mask, code = np.empty((n, 4), dtype=bool), np.empty(n, dtype=np.int64)
        ref, obs = np.empty((n, 3, 4)), np.empty((n, OBS_SIZE), dtype=np.float32)
        kernel.step(
            self.x, command, self.thrust_center, self.thrust_half, float(p.arm_length), float(p.drag_coefficient),
            self.mass, self.J, float(p.gravity),
            dist.params if dist is not None else self._no_disturbance, dist is not None, *terms,
            t0, self.t, self.reference_params, self.dt, self.substeps,
            plant.MAX_TILT, plant.MAX_RATE, plant.MAX_POSITION_ERROR,
            self._obs_scale, self._fine_scale,
            x_new, applied, sat_mask, body, code, ref, err, d_now, obs,
        )
        self.x = x_new
        self.last_input = applied
        self.first[:] = False
        self._keep_observation(obs)
        truncated = self.step_count >= self.scenario.num_steps
        normalized = (applied - self.thrust_center) / self.thrust_half
        reward = self.reward_weights(err, (normalized * normalized).sum(axis=1) / 4.0, sat_mask, code)
        info = {
            "time": self.t.copy(),
            "position": x_new[:, 0:3].copy(),
            "attitude": x_new[:, 3:6].copy(),
            "velocity": x_new[:, 6:9].copy(),
            "euler_rate": x_new[:, 9:12].copy(),
            "reference": ref[:, 0].copy(),
            "tracking_error": err,
            "disturbance": d_now,
            "applied_input": applied,
            "commanded_input": command.copy(),
            "saturated": sat_mask,
            "body_input": body,
        }
        return reward, code, truncated, info


def _disturbance_terms(spec: Any) -> tuple:
    """The terms of a :class:`PowerSinusoidSum` as the step kernel takes them (placeholders for None)."""
    if spec is None:
        return np.zeros(1), np.zeros(1), np.zeros(1), np.ones(1, dtype=np.int64), 0.0, 1.0
    return (
        np.asarray(spec.amplitude, dtype=float), np.asarray(spec.frequency, dtype=float),
        np.asarray(spec.phase, dtype=float), np.asarray(spec.power, dtype=np.int64),
        float(spec.decay_amplitude), float(spec.decay_time),
    )


def _starts_fixed(scenario: TrajectoryScenario, params: plant.QuadrotorParams, disturbance: Any) -> tuple | None:
    """``(x0, reference parameters, mass, J, disturbance parameters)`` of every copy's start if the scenario
    draws no random number at reset (what ``TrajectoryBatch.reset`` would set), else None.

    Found by running the draws on a generator and checking that its state did not move, so a scenario or
    effect that starts to draw numbers is never taken for a fixed one.
    """
    if type(disturbance) not in (type(None), PowerSinusoidSumState):
        return None
    rng = np.random.default_rng(0)
    before = rng.bit_generator.state
    x0 = scenario.sample_initial_state(rng)
    ref0 = scenario.sample_reference(rng)
    mass_factor, inertia_factor = scenario.sample_model_scale(rng)
    d0 = disturbance.spec.sample(rng) if disturbance is not None else None
    if rng.bit_generator.state != before:
        return None
    return x0, ref0, params.mass * mass_factor, params.J * inertia_factor, d0


class QuadrotorTrajectoryEnv(BatchEnv):
    """Quadrotor 6-DOF trajectory tracking with rotor-thrust limits and lumped disturbances (paper 003).

    The plant is paper 003's Newton-Euler model (:mod:`uavgym.plants.quadrotor_6dof`): translational
    accelerations from the total thrust U1 and the attitude, Euler-angle accelerations from U2..U4 with the
    gyroscopic coupling terms, lumped disturbances d1..d6 on every channel. The task is to follow the
    scenario's position-and-yaw reference with four rotor thrusts.

    ## Action space

    ``Box(-1, 1, (4,), float32)``: normalised rotor thrusts F1..F4; ``F = thrust_min + (a + 1) / 2 *
    (thrust_max - thrust_min)``, i.e. -1 is a stopped rotor and +1 full thrust (10 N by default, our
    choice, see :class:`~uavgym.plants.quadrotor_6dof.QuadrotorParams`); hover is a = -0.02. Actions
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

    Set by the scenario (:mod:`uavgym.scenarios.quadrotor_6dof`): ``paper`` (default), ``paper-nominal``,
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

    termination_reasons = TERMINATION_REASONS
    headline_metric = "sdte_m"
    """The :meth:`episode_metrics` key the learned-vs-model-based comparison is about: steady-state SDTE of the position (paper 003's Table 1)."""
    default_reward = DEFAULT_REWARD

    def __init__(
        self,
        scenario: str | TrajectoryScenario = "paper",
        params: plant.QuadrotorParams | None = None,
        reward: TrackingReward | None = None,
        render_mode: str | None = None,
    ) -> None:
        self._check_render_mode(render_mode)
        self.scenario = get_scenario(scenario)
        self.params = self._params(params, plant.QuadrotorParams)
        self._use_batch(TrajectoryBatch(self.scenario, self.params, 1, self._reward(reward)))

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
