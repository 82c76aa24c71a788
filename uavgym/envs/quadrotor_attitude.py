"""``uavgym/QuadrotorAttitude-v0``: quadrotor attitude tracking under torque saturation (paper 000)."""

from __future__ import annotations

from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from uavgym import metrics
from uavgym.control import ControlSpec, Measurement
from uavgym.effects.disturbances import SinusoidalDisturbanceState
from uavgym.effects.saturation import saturate, saturated
from uavgym.integrators import integrate_zoh, substeps_for
from uavgym.plants import quadrotor_attitude as plant
from uavgym.rewards import TrackingReward
from uavgym.scenarios.quadrotor_attitude import AttitudeScenario, get_scenario
from uavgym.validation import check_action

OBS_ANGLE = 0.5
"""Attitude scale of the observation (rad)."""
OBS_RATE = 2.0
"""Rate scale of the observation (rad/s)."""
OBS_ERROR = 0.05
"""Tracking-error scale of the observation (rad)."""
OBS_SIZE = 18
"""Length of the flat observation."""

DEFAULT_REWARD = TrackingReward(error_scale=0.002, error_shape="log")
"""The attitude env's reward weights (our choice; 0.002 rad is below the paper's steady-state RMS)."""

TERMINATION_REASONS = {
    1: "non-finite state (the simulation diverged)",
    2: f"attitude beyond |phi|, |theta| <= {plant.MAX_TILT} rad",
    3: f"body rate beyond {plant.MAX_RATE} rad/s",
}


class AttitudeBatch:
    """N copies of the attitude plant in one scenario, stepped together (the batch-first core of the env).

    Holds the true state, the per-copy plant inertia and disturbance parameters, and the time; turns
    physical torque commands into the next state, the reward and the truth for metrics.
    """

    def __init__(
        self,
        scenario: AttitudeScenario,
        params: plant.AttitudeParams,
        num_envs: int,
        reward: TrackingReward,
    ) -> None:
        self.scenario = scenario
        self.params = params
        self.num_envs = num_envs
        self.reward_weights = reward
        self.substeps = substeps_for(scenario.control_period, scenario.physics_step)
        self.dt = scenario.control_period
        limit = np.full(3, params.torque_limit)
        self.spec = ControlSpec(
            dt=self.dt,
            input_low=-limit,
            input_high=limit,
            model=params,
            input_names=("tau_x", "tau_y", "tau_z"),
            observe=self.observation,
            observation_size=OBS_SIZE,
        )
        self.x = np.zeros((num_envs, 6))
        self.t = np.zeros(num_envs)
        self.step_count = np.zeros(num_envs, dtype=np.int64)
        self.last_input = np.zeros((num_envs, 3))
        self.first = np.ones(num_envs, dtype=bool)
        self.J = np.tile(params.J, (num_envs, 1))
        self.disturbance = (
            SinusoidalDisturbanceState(scenario.disturbance, num_envs) if scenario.disturbance is not None else None
        )

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """Start new episodes in copies ``rows``, copy ``rows[j]`` drawing from ``rngs[j]``.

        Draw order per copy (fixed, so seeds reproduce): initial state, inertia factor, disturbance.
        """
        for rng, row in zip(rngs, rows):
            self.x[row] = self.scenario.sample_initial_state(rng)
            self.J[row] = self.params.J * self.scenario.sample_inertia_scale(rng)
        if self.disturbance is not None:
            self.disturbance.reset(rngs, rows)
        rows = np.asarray(rows, dtype=int)
        self.t[rows] = 0.0
        self.step_count[rows] = 0
        self.last_input[rows] = 0.0
        self.first[rows] = True

    def disturbance_at(self, t: np.ndarray) -> np.ndarray:
        """True d_tau (N, 3) at times t (N,)."""
        if self.disturbance is None:
            return np.zeros((self.num_envs, 3))
        return self.disturbance(t)

    def reference_at(self, t: np.ndarray) -> np.ndarray:
        """Theta_d and its first two derivatives, (N, 3, 3)."""
        return self.scenario.reference(t)

    def measurement(self) -> Measurement:
        """What the vehicle measures now (this plant: exact attitude and rates)."""
        return Measurement(
            t=self.t.copy(),
            y=self.x.copy(),
            reference=self.reference_at(self.t),
            last_input=self.last_input.copy(),
            first=self.first.copy(),
        )

    def observation(self, m: Measurement) -> np.ndarray:
        """Normalised flat observation (N, 18) built from a measurement (see the env docstring)."""
        att, rate = m.y[:, :3], m.y[:, 3:]
        ref, ref_rate = m.reference[:, 0], m.reference[:, 1]
        obs = np.concatenate(
            [
                att / OBS_ANGLE,
                rate / OBS_RATE,
                ref / OBS_ANGLE,
                ref_rate / OBS_RATE,
                (att - ref) / OBS_ERROR,
                m.last_input / self.params.torque_limit,
            ],
            axis=1,
        )
        return obs.astype(np.float32)

    def truth(self) -> dict[str, np.ndarray]:
        """Hidden truth for metrics at the current time."""
        ref = self.reference_at(self.t)
        return {
            "time": self.t.copy(),
            "attitude": self.x[:, :3].copy(),
            "rate": self.x[:, 3:].copy(),
            "reference": ref[:, 0].copy(),
            "tracking_error": self.x[:, :3] - ref[:, 0],
            "disturbance": self.disturbance_at(self.t),
        }

    def step(self, command: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Apply torque commands (N, 3) in N m for one control period.

        :return: reward (N,), termination code (N,) (0 = running, else a key of ``TERMINATION_REASONS``),
            truncated (N,), and the truth after the step plus the applied/commanded input and saturation.
        """
        limit = self.params.torque_limit
        applied = saturate(command, limit)
        sat_mask = saturated(command, limit)
        t0 = self.t.copy()
        J = self.J

        def f(x: np.ndarray, tau: float) -> np.ndarray:
            return plant.derivatives(x, applied, self.disturbance_at(t0 + tau), J)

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
        tilt = np.any(np.abs(np.nan_to_num(x_new[:, :2], nan=np.inf)) > plant.MAX_TILT, axis=1)
        code[finite & tilt] = 2
        fast = np.any(np.abs(np.nan_to_num(x_new[:, 3:], nan=np.inf)) > plant.MAX_RATE, axis=1)
        code[finite & ~tilt & fast] = 3
        truncated = self.step_count >= self.scenario.num_steps

        info = self.truth()
        w = self.reward_weights
        err = np.nan_to_num(info["tracking_error"], nan=0.0, posinf=0.0, neginf=0.0)
        reward = -(
            w.error_cost(err)
            + w.effort * np.mean((applied / limit) ** 2, axis=1)
            + w.saturation * np.mean(sat_mask, axis=1)
        )
        reward = np.where(code > 0, -w.termination_penalty, reward)
        info.update(applied_input=applied, commanded_input=command.copy(), saturated=sat_mask)
        return reward, code, truncated, info


def _row(batch_info: dict[str, np.ndarray], row: int = 0) -> dict[str, Any]:
    """One copy's entries of a batch info dict, copied so later steps cannot change them."""
    return {k: (v[row].item() if v.ndim == 1 else v[row].copy()) for k, v in batch_info.items()}


class QuadrotorAttitudeEnv(gym.Env):
    """Quadrotor attitude tracking with input torque saturation and torque disturbances (paper 000).

    The plant is ``Theta_dot = W(Theta) omega``, ``J omega_dot = -omega x J omega + sat(tau) + d``
    (:mod:`uavgym.plants.quadrotor_attitude`). The task is to make the Euler angles follow the scenario's
    reference while external torques push the vehicle and the motors can give at most ``tau_bar`` per axis.

    ## Action space

    ``Box(-1, 1, (3,), float32)``: normalised body torques; ``tau = a * tau_bar`` (N m), tau_bar =
    ``params.torque_limit`` (0.8 N m by default, our choice, see :class:`AttitudeParams`). An action of
    +-1 is a saturated command. Actions outside [-1, 1], NaN/inf or of the wrong shape raise.

    ## Observation space

    ``Box(-inf, inf, (18,), float32)``, built only from what the vehicle measures (here, exact attitude
    and body rates) and the reference:

    | index | quantity | scale |
    |---|---|---|
    | 0-2 | measured phi, theta, psi | / 0.5 rad |
    | 3-5 | measured p, q, r | / 2 rad/s |
    | 6-8 | reference Theta_d | / 0.5 rad |
    | 9-11 | reference rate Theta_d_dot | / 2 rad/s |
    | 12-14 | tracking error Theta - Theta_d | / 0.05 rad |
    | 15-17 | torque applied over the last period | / tau_bar |

    Controllers get the same information in structured form through ``env.unwrapped.measurement``
    (:class:`uavgym.control.Measurement`, including the reference's second derivative).

    ## Reward

    :class:`uavgym.rewards.TrackingReward` with :data:`DEFAULT_REWARD`:
    ``-log(1 + (||e|| / 0.002 rad)^2) - 0.01 * mean((tau / tau_bar)^2) - 0.1 * (fraction of saturated
    axes)`` per step, and ``-100`` on a diverged step (weights: ours). The log form keeps the small
    steady-state errors visible next to the initial transient; with a quadratic cost residual SAC learned to
    speed up the transient and made the steady state worse (see the issue note of the residual-RL work).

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

    ``gym.make("uavgym/QuadrotorAttitude-v0", scenario="paper", params=None, reward=None)``

    :param scenario: a scenario name or an :class:`AttitudeScenario`
    :param params: plant parameters (:class:`AttitudeParams`); the paper's J and our tau_bar by default
    :param reward: reward weights (:class:`TrackingReward`); :data:`DEFAULT_REWARD` if None
    """

    metadata = {"render_modes": []}
    default_reward = DEFAULT_REWARD

    def __init__(
        self,
        scenario: str | AttitudeScenario = "paper",
        params: plant.AttitudeParams | None = None,
        reward: TrackingReward | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported (this env has no renderer)")
        self.scenario = get_scenario(scenario)
        self.params = params if params is not None else plant.AttitudeParams()
        if not isinstance(self.params, plant.AttitudeParams):
            raise TypeError(f"params must be an AttitudeParams, got {type(self.params).__name__}")
        self.batch = AttitudeBatch(self.scenario, self.params, 1, reward or self.default_reward)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(OBS_SIZE,), dtype=np.float32)
        self.measurement: Measurement | None = None

    @property
    def control_spec(self) -> ControlSpec:
        """Sample time, torque limits and the nominal model, for building controllers."""
        return self.batch.spec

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

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.batch.reset([self.np_random], [0])
        self.measurement = self.batch.measurement()
        info = _row(self.batch.truth())
        return self.batch.observation(self.measurement)[0], info

    def step(self, action):
        if self.measurement is None:
            raise RuntimeError("call reset() before step()")
        a = check_action(action, self.action_space.shape)
        torque = self.batch.spec.denormalize(a)[None, :]
        previous_obs = self.batch.observation(self.measurement)[0]
        reward, code, truncated, info = self.batch.step(torque)
        info = _row(info)
        terminated = bool(code[0] > 0)
        if terminated:
            info["termination"] = TERMINATION_REASONS[int(code[0])]
        self.measurement = self.batch.measurement()
        obs = self.batch.observation(self.measurement)[0]
        if not np.all(np.isfinite(obs)):
            obs = previous_obs
        return obs, float(reward[0]), terminated, bool(truncated[0]), info
