"""``uavgym/FixedWingAttitude-v0``: fixed-wing attitude (alpha, beta, mu) under gusts, sensor faults and
input/output saturation (paper 001)."""

from __future__ import annotations

import contextlib
from typing import Any, Mapping, Sequence

import numpy as np

from uavgym import kernels, metrics
from uavgym.control import ControlSpec, Measurement
from uavgym.effects.disturbances import SinusoidalDisturbanceState, StepDisturbanceState
from uavgym.effects.faults import ErfSensorFaultState
from uavgym.effects.noise import MeasurementNoiseState
from uavgym.effects.turbulence import DiscreteGustState, DrydenTurbulenceState
from uavgym.envs.base import BatchEnv, KeptObservation
from uavgym.integrators import substeps_for
from uavgym.plants import fixed_wing as plant
from uavgym.plants.fixed_wing_model import inertia_constants
from uavgym.render import Scene, aerospace_rotation
from uavgym.rewards import TrackingReward
from uavgym.scenarios.fixed_wing import FixedWingScenario, get_scenario

OBS_ANGLE, OBS_RATE, OBS_ERROR = 0.3, 1.0, 0.05
"""Observation scales: attitude and reference (rad), body rates (rad/s), tracking error (rad)."""
OBS_SIZE = 18
"""Length of the flat observation (see the env docstring)."""

EXPERT_ERROR = (0.013, 0.013, 0.012)
"""The paper's expert's steady-state RMS error per axis (alpha, beta, mu; rad) on ``randomized`` (t >= 5 s,
calibration seeds 500-504: ``python benchmarks/error_scales.py``): the reward's error scale and the scale of
the fine error in the observation."""

DEFAULT_REWARD = TrackingReward(error_scale=EXPERT_ERROR)
"""The fixed-wing env's reward weights (:mod:`uavgym.rewards`; scale :data:`EXPERT_ERROR`)."""

OBS_SCALE = np.array([OBS_ANGLE] * 3 + [OBS_RATE] * 3 + [OBS_ANGLE] * 3 + [OBS_ERROR] * 3)
"""Per-entry scales of the first 12 observation entries."""
FINE_SCALE = np.asarray(EXPERT_ERROR)
"""Scales of the fine errors asinh(e / s) (:func:`uavgym.scaling.fine_error`)."""
ENVELOPE = np.array([plant.MAX_AERO_ANGLE, plant.MIN_AIRSPEED, plant.MAX_RATE, plant.MAX_BANK])
"""The flight envelope the termination codes 2-5 check (:data:`TERMINATION_REASONS`)."""

TERMINATION_REASONS = {
    1: "non-finite state (the simulation diverged)",
    2: f"|alpha| or |beta| beyond {np.rad2deg(plant.MAX_AERO_ANGLE):.0f} deg",
    3: f"airspeed below {plant.MIN_AIRSPEED:g} m/s (airspeed collapse)",
    4: f"body rate beyond {plant.MAX_RATE:g} rad/s",
    5: f"|mu| beyond {np.rad2deg(plant.MAX_BANK):.0f} deg (upset)",
}


def _quiet() -> contextlib.AbstractContextManager:
    """numpy's floating-point warnings off where the kernels run as Python (kernels off): a diverging copy
    gives inf and nan there, as it does compiled."""
    return contextlib.nullcontext() if kernels.enabled() else np.errstate(all="ignore")


class FixedWingBatch(KeptObservation):
    """N copies of the fixed-wing plant in one scenario, stepped together (the env's batch-first core).

    Per control period: the command (control moments) is saturated (+-u_bar_2, the rule of
    :func:`uavgym.effects.saturation.saturate`) and held; the 1-cosine gust and d2 are evaluated at each RK4
    stage's time, the Dryden gust is held over the period; RK4 sub-steps integrate the 6-DOF plant
    (:func:`uavgym.plants.fixed_wing.derivatives`). The measurement is y = [sat1(chi1 + s), p, q, r]: the faulty
    attitude clipped at +-u_bar_1 (the same saturation) and the rate gyros (**our choice**: paper 001 measures
    chi1 only; with chi1 alone chi2 and d1 enter alpha/beta/mu only as the sum g1 chi2 + d1 and cannot be
    told apart, so we add the gyros every fixed-wing autopilot has, unfaulted).

    The whole period (saturation, effects, RK4, truth, termination code, measurement and observation) is
    :func:`uavgym.kernels.fixed_wing.step`, one loop over the copies, compiled when kernels are on and run by
    Python on the same functions when they are off; the reward follows it (:class:`TrackingReward`).

    Same interface as :class:`uavgym.envs.quadrotor_delay.DelayBatch`: ``reset(rngs, rows)``,
    ``measurement()``, ``observation(m)``, ``truth(rows)``, ``step(command)``, ``spec``.
    """

    def __init__(self, scenario: FixedWingScenario, num_envs: int, reward: TrackingReward) -> None:
        p = scenario.params  # the nominal airframe the controllers are told (through the model)
        self.scenario, self.num_envs, self.reward_weights = scenario, num_envs, reward
        self.params = scenario.simulated_params()  # the airframe simulated
        self.dt = scenario.control_period
        self.substeps = substeps_for(scenario.control_period, scenario.physics_step)
        self.limit = p.input_limit
        self.output_limit = None if scenario.output_limit is None else np.asarray(scenario.output_limit, float)
        self.trim = plant.trim(p)
        self.model = scenario.model()
        self.spec = ControlSpec(
            dt=self.dt,
            input_low=-self.limit,
            input_high=self.limit.copy(),
            model=self.model,
            input_names=("L_c", "M_c", "N_c"),
            observe=self.observation,
            observation_size=OBS_SIZE,
        )
        self.gust = DiscreteGustState(scenario.gust, num_envs) if scenario.gust is not None else None
        self.turbulence = (DrydenTurbulenceState(scenario.turbulence, num_envs, self.dt)
                           if scenario.turbulence is not None else None)
        self.d2 = [SinusoidalDisturbanceState(d, num_envs) for d in scenario.d2]
        self.step_disturbance = (StepDisturbanceState(scenario.step_disturbance, num_envs)
                                 if scenario.step_disturbance is not None else None)
        self.noise = (MeasurementNoiseState(scenario.measurement_noise, num_envs)
                      if scenario.measurement_noise is not None else None)
        self.fault = ErfSensorFaultState(scenario.fault, num_envs) if scenario.fault is not None else None
        self.x = np.zeros((num_envs, 12))
        self.t = np.zeros(num_envs)
        self.step_count = np.zeros(num_envs, dtype=np.int64)
        self.last_input = np.tile(self.trim.moment, (num_envs, 1))
        self.first = np.ones(num_envs, dtype=bool)
        # the step's functions (:mod:`uavgym.kernels.fixed_wing`; importing it imports numba, so not at the
        # import of this module)
        from uavgym.kernels import fixed_wing as kernel

        self._kernel = kernel
        self._kernel_args = self._effect_arrays()
        # the reference depends on the time alone and t = step_count * dt: every step of an episode is
        # evaluated once, here, and looked up by step count
        self._reference_table = scenario.reference(np.arange(scenario.num_steps + 1) * self.dt)
        # what the last step computed of the state it left (the Dryden gust held next, the truth row with
        # the measurement, the reference), valid while ``t`` is the array it belongs to
        self._held_now, self._observed_now, self._reference_now, self._now_key = None, None, None, None
        self._no_noise, self._calm = np.zeros((num_envs, 6)), np.zeros((num_envs, 3))
        self._no_dryden = (np.zeros((num_envs, 3, 2)), np.zeros((num_envs, 3, 2)), np.zeros((num_envs, 3)))
        turbulence = self.turbulence
        self._dryden_filter = ((turbulence.Phi, turbulence.chol, turbulence.C) if turbulence is not None else
                               (np.zeros((3, 2, 2)), np.zeros((3, 2, 2)), np.zeros((3, 2))))
        #: threads the step kernel may use for large batches (results do not depend on it)
        self.threads = 1

    def _effect_arrays(self) -> dict[str, Any]:
        """The constant arguments of the kernels (:mod:`uavgym.kernels.fixed_wing`) and the per-copy arrays of
        the effects (the effect states' own arrays, changed in place at reset; zeros for an effect the
        scenario lacks)."""
        n, sc, model = self.num_envs, self.scenario, self.model
        return dict(
            gust=self.gust.params if self.gust is not None else np.zeros((n, 4)),
            duration=self.gust.spec.duration if self.gust is not None else 0.0,
            steps=self.step_disturbance.params if self.step_disturbance is not None else np.zeros((n, 3)),
            step_time=(self.step_disturbance.time.astype(float) if self.step_disturbance is not None
                       else np.zeros(3)),
            has_step=self.step_disturbance is not None,
            fault=self.fault.params if self.fault is not None else np.zeros((n, 3)),
            fault_rate=self.fault.rate if self.fault is not None else np.ones(3),
            fault_start=float(sc.fault.start) if self.fault is not None else 0.0,
            has_fault=self.fault is not None,
            output_limit=self.output_limit if self.output_limit is not None else np.ones(3),
            has_output_limit=self.output_limit is not None,
            P=plant.aero_constants(self.params), K=plant.throttle_constants(self.params),
            Ji=plant.inverse_inertia(self.params), P0=plant.aero_constants(sc.params),
            C0=inertia_constants(sc.params), nominal=np.array([model.airspeed, model.density, model.thrust]),
        )

    def _sines(self) -> np.ndarray:
        """d2's sinusoids of every copy, (N, S, 3, 3)."""
        if not self.d2:
            return np.zeros((self.num_envs, 0, 3, 3))
        return np.stack([d.params for d in self.d2], axis=1)

    # ---------------------------------------------------------------- episode start

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """Start new episodes in copies ``rows``, copy ``rows[j]`` drawing from ``rngs[j]``.

        Draw order per copy (fixed, so seeds reproduce): initial attitude, gust, turbulence, d2 sinusoids,
        d2 step, fault, measurement noise.
        """
        rows = np.asarray(rows, dtype=int)
        rngs = list(rngs)
        p = self.params
        chi0 = np.stack([self.scenario.sample_initial_attitude(rng) for rng in rngs]) if len(rngs) else np.zeros((0, 3))
        for effect in (self.gust, self.turbulence, *self.d2, self.step_disturbance, self.fault, self.noise):
            if effect is not None:
                effect.reset(rngs, rows)
        self._kernel_args["sines"] = np.ascontiguousarray(self._sines())
        self.x = self.x.copy()
        if rows.size:
            self.x[rows] = plant.state_from_wind_angles(chi0[:, 0], chi0[:, 1], chi0[:, 2], p.trim_airspeed,
                                                        p.trim_altitude)
        self.t = self.t.copy()
        self.t[rows] = 0.0
        self.step_count[rows] = 0
        self.last_input = self.last_input.copy()
        self.last_input[rows] = self.trim.moment
        self.first[rows] = True

    # ---------------------------------------------------------------- effects

    def _held_wind(self) -> np.ndarray:
        """The Dryden gust (N, 3) held over the period that starts now (zeros without turbulence)."""
        if self.turbulence is None:
            return self._calm
        if self._now_key is self.t:
            return self._held_now
        return self.turbulence.value()

    def disturbance_d2(self, t: np.ndarray) -> np.ndarray:
        """Paper 001's d2 (N, 3) (rad/s^2) at times ``t``: the sinusoids plus the step."""
        out = np.zeros((t.shape[0], 3))
        for d in self.d2:
            out = out + d(t)
        return out + self.step_disturbance(t) if self.step_disturbance is not None else out

    # ---------------------------------------------------------------- what is known

    def reference_at(self, t: np.ndarray) -> np.ndarray:
        """chi1d and its first two derivatives, (N, 3, 3)."""
        return self.scenario.reference(t)

    def _reference(self, step_count: np.ndarray) -> np.ndarray:
        """:meth:`reference_at` the times ``step_count * dt``, from the table when the episodes fit it."""
        if self._now_key is self.t and step_count is self.step_count:
            return self._reference_now
        rows = self._reference_table.shape[0]
        if (step_count[0] < rows if step_count.size == 1 else step_count.max(initial=0) < rows):
            return self._reference_table[step_count]
        return self.reference_at(step_count * self.dt)

    def _observed(self) -> np.ndarray:
        """:func:`uavgym.kernels.fixed_wing.observe` of every copy now, (N, TRUTH_SIZE)."""
        if self._now_key is self.t:
            return self._observed_now
        a = self._kernel_args
        out = np.empty((self.num_envs, self._kernel.TRUTH_SIZE))
        noise = self.noise.at(self.step_count) if self.noise is not None else self._no_noise
        with _quiet():
            self._kernel.observe_batch(
                self.x, self.last_input, self.t, self._held_wind(), a["gust"], a["duration"], a["sines"], a["steps"],
                a["step_time"], a["has_step"], a["fault"], a["fault_rate"], a["fault_start"], a["has_fault"],
                a["output_limit"], a["has_output_limit"], noise, self.noise is not None, a["P"], a["K"], a["Ji"],
                a["P0"], a["C0"], a["nominal"], out,
            )
        return out

    def measurement(self) -> Measurement:
        """y = [sat1(chi1 + s), p, q, r] now (class docstring); with the scenario's ``measurement_noise``
        n = [n1, n2] (:class:`~uavgym.effects.noise.MeasurementNoiseState`, one sample per step),
        y = [sat1(chi1 + n1 + s), p + n2]."""
        return Measurement(
            t=self.t.copy(),
            y=self._observed()[:, 22:28].copy(),
            reference=self._reference(self.step_count).copy(),
            last_input=self.last_input.copy(),
            first=self.first.copy(),
        )

    def observation(self, m: Measurement) -> np.ndarray:
        """Normalised flat observation (N, 18) from a measurement only (see the env docstring;
        :func:`uavgym.kernels.fixed_wing.observation`)."""
        out = np.empty((m.y.shape[0], OBS_SIZE), dtype=np.float32)
        self._kernel.observation_batch(
            np.ascontiguousarray(m.y, dtype=float), np.ascontiguousarray(m.reference, dtype=float),
            np.ascontiguousarray(m.last_input, dtype=float), self.spec.input_low, self.spec.input_high, OBS_SCALE,
            FINE_SCALE, out,
        )
        return out

    def truth(self, rows: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Hidden truth for metrics at the current time (of the copies ``rows`` only, if given: computed for
        all copies and selected, so a row does not depend on which others are asked for).

        ``d1`` and ``d2`` are the *lumped* disturbances the observers estimate: the plant's true rates minus
        the controllers' nominal model at the true state, d1 = chi1_dot - f1_0(chi1) - g1(chi1) chi2 and
        d2 = chi2_dot - f2_0(chi1, chi2) - g2 u (f1_0, f2_0 at the trim airspeed, density and thrust and
        gamma = 0; u the input held now), chi1_dot a central difference along the plant's x_dot
        (:func:`uavgym.kernels.fixed_wing.observe`).
        """
        out = self._truth_of(self._observed().copy(), self._reference(self.step_count)[:, 0].copy())
        if rows is None:
            return out
        rows = np.asarray(rows, dtype=int)
        return {k: v[rows] for k, v in out.items()}

    def _truth_of(self, row: np.ndarray, reference: np.ndarray, error: np.ndarray | None = None
                  ) -> dict[str, np.ndarray]:
        """The truth dict of the kernel's rows (N, TRUTH_SIZE) (views of ``row``), chi1d (N, 3) and the
        tracking error chi1 - chi1d (computed here if not given)."""
        chi1 = row[:, 0:3]
        return {
            "time": self.t.copy(),
            "state": self.x.copy(),
            "chi1": chi1,
            "chi2": self.x[:, 9:12].copy(),
            "output": chi1,
            "reference": reference,
            "tracking_error": chi1 - reference if error is None else error,
            "airspeed": row[:, 3],
            "gust": row[:, 4:7],
            "fault": row[:, 10:13],
            "measured_attitude": row[:, 13:16],
            "d1": row[:, 16:19],
            "d2": row[:, 19:22],
            "disturbance": row[:, 7:10],
        }

    # ---------------------------------------------------------------- one control period

    def step(self, command: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Apply control moments (N, 3) (N m) for one control period (:func:`uavgym.kernels.fixed_wing.step`).

        :return: reward (N,), termination code (N,) (0 = running, else a key of ``TERMINATION_REASONS``),
            truncated (N,), and the truth after the step plus ``applied_input`` (the saturated command),
            ``commanded_input``, ``saturated`` (input at its limit) and ``output_saturated`` (measured
            attitude at its limit).
        """
        command = np.ascontiguousarray(command, dtype=float)
        n = self.num_envs
        if command.shape != (n, 3):
            raise ValueError(f"command must have shape {(n, 3)}, got {command.shape}")
        a, turbulence = self._kernel_args, self.turbulence
        step_count = self.step_count + 1
        t1 = step_count * self.dt
        reference = self._reference(step_count)
        if turbulence is not None:
            dryden = (turbulence.state, turbulence.period_noise(), turbulence.sigma)
            dryden_out = np.empty((n, 3, 2))
        else:
            dryden, dryden_out = self._no_dryden, self._no_dryden[0]
        x_new, applied, error, held_next = np.empty((n, 12)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        sat_mask, code, effort = np.empty((n, 3), dtype=bool), np.empty(n, dtype=np.int64), np.empty(n)
        row, obs = np.empty((n, self._kernel.TRUTH_SIZE)), np.empty((n, OBS_SIZE), dtype=np.float32)
        noise = self.noise.at(step_count) if self.noise is not None else self._no_noise
        # the per-copy arguments of the kernel (rows split over threads), then its constants
        copies = (self.x, command, self.t, t1, self._held_wind(), a["gust"], a["sines"], a["steps"], *dryden,
                  a["fault"], noise, reference, x_new, applied, sat_mask, effort, code, error, held_next, dryden_out,
                  row, obs)
        constants = (self.limit, a["duration"], a["step_time"], a["has_step"], turbulence is not None, a["fault_rate"],
                     a["fault_start"], a["has_fault"], a["output_limit"], a["has_output_limit"], self.noise is not None,
                     self.spec.input_low, self.spec.input_high, OBS_SCALE, FINE_SCALE, ENVELOPE, a["P"], a["K"],
                     a["Ji"], a["P0"], a["C0"], a["nominal"], self._dryden_filter, self.dt, self.substeps)

        def run(rows: slice) -> None:
            self._kernel.step(*(v[rows] for v in copies), *constants)

        with _quiet():
            if self.threads > 1:
                kernels.for_row_chunks(run, n, self.threads)
            else:
                self._kernel.step(*copies, *constants)
        if turbulence is not None:
            turbulence.take_period(dryden_out)
        self.step_count = step_count
        self.t = t1
        self.x = x_new
        self.last_input = applied
        self.first = np.zeros(n, dtype=bool)
        self._held_now, self._observed_now, self._reference_now, self._now_key = held_next, row, reference, t1
        self._keep_observation(obs)
        truncated = step_count >= self.scenario.num_steps
        reward = self.reward_weights(error, effort, sat_mask, code)
        info = self._truth_of(row, reference[:, 0].copy(), error)
        info.update(applied_input=applied.copy(), commanded_input=command.copy(), saturated=sat_mask,
                    output_saturated=row[:, 28:31] > 0.5)
        return reward, code, truncated, info


class FixedWingAttitudeEnv(BatchEnv):
    """Fixed-wing attitude tracking under gusts, sensor faults and input/output saturation (paper 001).

    Plant (:mod:`uavgym.plants.fixed_wing`): a body-axis 6-DOF rigid aircraft (the Aerosonde coefficients
    of Beard & McLain App. E, mass and inertia scaled to trim at alpha = 1 deg at 100 m/s and 3000 m: our
    choice), ISA density at altitude, an autothrottle holding 100 m/s, gusts through the air-relative
    velocity. The task is paper 001's: make chi1 = [alpha, beta, mu] follow chi1d with the control moments,
    seeing only the faulty, saturated attitude and the rate gyros.

    ## Action space

    ``Box(-1, 1, (3,), float32)``: control moments [L_c, M_c, N_c] = a u_bar_2, u_bar_2 = 500 N m per axis
    (our choice). Actions outside [-1, 1], non-finite or of the wrong shape raise.

    ## Observation space

    ``Box(-inf, inf, (18,), float32)``, built only from the measurement and the reference:

    | block | quantity | scale |
    |---|---|---|
    | 3 | measured attitude sat1(chi1 + s) (faulty, saturated) | / 0.3 rad |
    | 3 | body rates p, q, r from the gyros | / 1 rad/s |
    | 3 | reference chi1d | / 0.3 rad |
    | 3 | measured attitude - reference | / 0.05 rad |
    | 3 | the moment applied over the last period | / u_bar_2 |
    | 3 | fine error asinh((measured attitude - reference) / s) | s = :data:`EXPERT_ERROR` (rad, per axis) |

    The true attitude is never in it. Controllers get the same as a :class:`uavgym.control.Measurement`
    through ``env.unwrapped.measurement``; ``control_spec.model`` (a
    :class:`~uavgym.plants.fixed_wing_model.FixedWingModel`) is the nominal model and the output limits.

    ## Reward

    The bounded two-scale reward of :mod:`uavgym.rewards` (:data:`DEFAULT_REWARD`) on the true attitude
    error e = chi1 - chi1d (rad), per-axis scale s = :data:`EXPERT_ERROR`, effort E = mean((u / u_bar_2)^2)
    of the applied moment, S = fraction of saturated axes: with q = mean_i (e_i / s_i)^2,
    b(q) = q / (1 + q) and c = [b(q) + b(q / 100^2)] / 2, ``r = 1 - (c + 0.01 E + 0.1 S) / 1.11`` in
    [0, 1] on every step alive and ``r = -1`` on the step that terminates the episode, so ending early never
    pays.

    ## Scenarios

    ``paper`` (default), ``paper-no-fault``, ``turbulence-light``, ``turbulence-moderate``,
    ``turbulence-severe``, ``randomized`` (:mod:`uavgym.scenarios.fixed_wing`, which says what is the paper's
    and what is ours).

    ## Episode end

    ``terminated`` when the state goes non-finite, |alpha| or |beta| exceeds 30 deg, the airspeed falls
    below 40 m/s, a body rate exceeds 10 rad/s or |mu| exceeds 90 deg (``info["termination"]``); ``truncated`` at the scenario's
    duration (20 s).

    ## Info

    The truth: ``time``, ``state`` (12), ``chi1`` / ``output`` (true alpha, beta, mu), ``chi2`` (true
    p, q, r), ``reference``, ``tracking_error``, ``airspeed``, ``gust`` (body axes, m/s), ``fault`` (s, rad),
    ``measured_attitude``, ``d1`` / ``d2`` (the lumped disturbances of the nominal model,
    :meth:`FixedWingBatch.truth`), ``disturbance`` (paper 001's injected d2); after a step also
    ``applied_input``, ``commanded_input``, ``saturated``, ``output_saturated``.

    ## Arguments

    ``gym.make("uavgym/FixedWingAttitude-v0", scenario="paper", reward=None, render_mode=None)``

    :param scenario: a scenario name, a custom one as ``module:attribute`` or ``file.py:attribute``,
        or a :class:`~uavgym.scenarios.fixed_wing.FixedWingScenario`
    :param reward: reward weights (:class:`TrackingReward`)
    :param render_mode: None or ``"rgb_array"`` (:meth:`render` draws :meth:`_scene`; see :mod:`uavgym.render`)

    ``reset(seed=None, options=None)`` takes no options: ``options`` must be None or an empty dict (anything
    else raises a ValueError naming it, before the env changes).
    """

    termination_reasons = TERMINATION_REASONS
    headline_metric = "rmse_rad"
    """The :meth:`episode_metrics` key the learned-vs-model-based comparison is about: attitude RMSE over alpha, beta, mu (paper 001's comparison)."""
    default_reward = DEFAULT_REWARD

    def __init__(self, scenario: str | FixedWingScenario = "paper", reward: TrackingReward | None = None,
                 render_mode: str | None = None) -> None:
        self._check_render_mode(render_mode)
        self.scenario = get_scenario(scenario)
        self.params = self.scenario.params
        self._use_batch(FixedWingBatch(self.scenario, 1, self._reward(reward)))

    def _scene(self, truth: Mapping[str, Any], last_input: np.ndarray) -> Scene:
        """The aircraft at its Euler attitude; in orange the attitude with the tracking error removed to
        first order (roll less the mu error, pitch less the alpha error, yaw plus the beta error); the
        errors of alpha, beta, mu (rad)."""
        phi, theta, psi = truth["state"][6:9]
        e_alpha, e_beta, e_mu = truth["tracking_error"]
        return Scene(
            body="fixed-wing",
            attitude=aerospace_rotation(phi, theta, psi),
            reference_attitude=aerospace_rotation(phi - e_mu, theta - e_alpha, psi + e_beta),
            errors=truth["tracking_error"],
            progress=truth["time"] / self.scenario.duration,
        )

    def episode_metrics(self, trajectory: dict[str, Any]) -> dict[str, float]:
        """Metrics of one recorded episode (:func:`uavgym.rollout.rollout`), SI units (rad, s).

        - ``rmse_<axis>_rad``: RMS tracking error of alpha, beta, mu over the whole run
        - ``rmse_rad``: the RMS over the three axes of those (the headline metric)
        - ``peak_<axis>_rad``: the largest |error| of each axis after ``steady_state_from``
        - ``settling_s``: :func:`~uavgym.metrics.settling_time` of all three errors in the scenario's
          ``convergence_band`` (inf if not converged at the end)
        - ``saturation_pct``: :func:`~uavgym.metrics.saturation_occurrence` fraction, in %
        - ``diverged``: 1 if the episode was terminated
        """
        sc = self.scenario
        t, e = np.asarray(trajectory["time"]), np.asarray(trajectory["tracking_error"])
        out: dict[str, float] = {}
        late = t >= sc.steady_state_from
        for i, name in enumerate(("alpha", "beta", "mu")):
            out[f"rmse_{name}_rad"] = float(metrics.rmse_per_axis(e[:, i])[0])
            out[f"peak_{name}_rad"] = float(np.max(np.abs(e[late, i]))) if late.any() else float("inf")
        out["rmse_rad"] = float(np.sqrt(np.mean(metrics.rmse_per_axis(e) ** 2)))
        out["settling_s"] = metrics.settling_time(t, e, band=sc.convergence_band)
        out["saturation_pct"] = 100.0 * metrics.saturation_occurrence(trajectory["saturated"]).fraction
        out["diverged"] = float(trajectory["termination"] is not None)
        return out
