"""``uavgym/FixedWingAttitude-v0``: fixed-wing attitude (alpha, beta, mu) under gusts, sensor faults and
input/output saturation (paper 001)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from uavgym import metrics
from uavgym.control import ControlSpec, Measurement
from uavgym.effects.disturbances import (
    SinusoidalDisturbanceState, StepDisturbanceState, SummedDisturbanceState, step_kernel_args,
)
from uavgym.effects.faults import ErfSensorFaultState, fault_kernel_args
from uavgym.effects.noise import MeasurementNoiseState
from uavgym.effects.turbulence import CalmTurbulence, DiscreteGustState, DrydenTurbulenceState, gust_kernel_args
from uavgym.envs.base import BatchEnv
from uavgym.envs.batch import Period, PlantBatch
from uavgym.plants import fixed_wing_attitude as plant
from uavgym.plants.fixed_wing_attitude import FixedWingParams
from uavgym.plants.fixed_wing_attitude_model import inertia_constants
from uavgym.render import Scene, aerospace_rotation
from uavgym.rewards import TrackingReward
from uavgym.scenarios.fixed_wing_attitude import FixedWingScenario, get_scenario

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

TRUTH_COLUMNS = {
    "chi1": slice(0, 3), "output": slice(0, 3), "airspeed": 3, "gust": slice(4, 7), "disturbance": slice(7, 10),
    "fault": slice(10, 13), "measured_attitude": slice(13, 16), "d1": slice(16, 19), "d2": slice(19, 22),
    "tracking_error": slice(31, 34), "reference": slice(34, 37),
}
"""The truth entries that are columns of a copy's kernel row (the row of
:data:`~uavgym.kernels.fixed_wing_attitude.TRUTH_SIZE` entries :func:`uavgym.kernels.fixed_wing_attitude.observe`
writes): name -> columns."""
MEASUREMENT_COLUMNS = slice(22, 28)
"""The measurement y = [sat1(chi1 + n1 + s), p + n2] in the kernel row."""
AT_LIMIT_COLUMNS = slice(28, 31)
"""1.0 where the measured attitude chi1 + s is at its output limit, else 0.0, in the kernel row."""

TERMINATION_REASONS = {
    1: "non-finite state (the simulation diverged)",
    2: f"|alpha| or |beta| beyond {np.rad2deg(plant.MAX_AERO_ANGLE):.0f} deg",
    3: f"airspeed below {plant.MIN_AIRSPEED:g} m/s (airspeed collapse)",
    4: f"body rate beyond {plant.MAX_RATE:g} rad/s",
    5: f"|mu| beyond {np.rad2deg(plant.MAX_BANK):.0f} deg (upset)",
}


class FixedWingAttitudeBatch(PlantBatch):
    """N copies of the fixed-wing plant in one scenario, stepped together (the env's batch-first core).

    Per control period: the command (control moments) is saturated (+-u_bar_2, the rule of
    :func:`uavgym.effects.saturation.saturate`) and held; the 1-cosine gust and d2 are evaluated at each RK4
    stage's time, the Dryden gust is held over the period; RK4 sub-steps integrate the 6-DOF plant
    (:func:`uavgym.plants.fixed_wing_attitude.derivatives`). The measurement is y = [sat1(chi1 + s), p, q, r]: the faulty
    attitude clipped at +-u_bar_1 (the same saturation) and the rate gyros (**our choice**: paper 001 measures
    chi1 only; with chi1 alone chi2 and d1 enter alpha/beta/mu only as the sum g1 chi2 + d1 and cannot be
    told apart, so we add the gyros every fixed-wing autopilot has, unfaulted); with the scenario's
    ``measurement_noise`` n = [n1, n2] (:class:`~uavgym.effects.noise.MeasurementNoiseState`, one sample per
    step), y = [sat1(chi1 + n1 + s), p + n2].

    The effects (:class:`uavgym.effects.protocol.Effect`), reset in this order (fixed, so seeds reproduce) after
    the initial attitude: :attr:`gust` (1-cosine), :attr:`turbulence` (Dryden), :attr:`disturbance` (paper 001's
    d2: its sinusoids, then a step), :attr:`fault` (the attitude sensors' erf fault) and :attr:`sensor_noise`
    (the noise enters before the fault and the output saturation, so it is not the base's additive
    :attr:`noise`, which stays None). The whole period (saturation, effects, RK4, truth, termination code,
    measurement and observation) is :func:`uavgym.kernels.fixed_wing_attitude.step`, one loop over the copies, compiled
    when kernels are on and run by Python on the same functions when they are off; the effects' arithmetic, their
    parameters and filter states are the effects' own (the kernel compiles their elementwise functions).
    """

    scenario_type = FixedWingScenario
    termination_reasons = TERMINATION_REASONS
    default_reward = DEFAULT_REWARD
    state_size = 12
    disturbance_channels = 3

    @property
    def params(self) -> FixedWingParams:
        """The airframe as simulated (:meth:`~uavgym.scenarios.fixed_wing_attitude.FixedWingScenario.simulated_params`);
        the controllers are told the scenario's ``plant``."""
        return self._simulated

    def control_spec(self) -> ControlSpec:
        limit = self.scenario.plant.input_limit
        return ControlSpec(
            dt=self.dt, input_low=-limit, input_high=limit.copy(), model=self.scenario.model(),
            input_names=("L_c", "M_c", "N_c"), observe=self.observation, observation_size=OBS_SIZE,
        )

    def setup(self) -> None:
        sc, n = self.scenario, self.num_envs
        self._simulated = sc.simulated_params()
        self.input_rest = plant.trim(sc.plant).moment
        self.gust = DiscreteGustState(sc.gust, n) if sc.gust is not None else None
        self.turbulence = DrydenTurbulenceState(sc.turbulence, n, self.dt) if sc.turbulence is not None else None
        sines = [SinusoidalDisturbanceState(d, n) for d in sc.d2]
        # the kernel reads every sinusoid's parameters from one array: each state's rows are a view of it, which
        # its reset fills in place
        self._sines = np.zeros((n, len(sines), 3, 3))
        for j, sine in enumerate(sines):
            sine.params = self._sines[:, j]
        steps = StepDisturbanceState(sc.step_disturbance, n) if sc.step_disturbance is not None else None
        parts = sines + ([steps] if steps is not None else [])
        self.disturbance = (None if not parts else parts[0] if len(parts) == 1 else SummedDisturbanceState(parts))
        self.fault = ErfSensorFaultState(sc.fault, n) if sc.fault is not None else None
        self.sensor_noise = (MeasurementNoiseState(sc.measurement_noise, n) if sc.measurement_noise is not None
                             else None)
        self.effects = tuple(e for e in (self.gust, self.turbulence, self.disturbance, self.fault, self.sensor_noise)
                             if e is not None)
        # the step's functions (:mod:`uavgym.kernels.fixed_wing_attitude`; importing it imports numba, so not at the
        # import of this module) and their per-copy arrays and constants: each effect's (the effects' own
        # ``*_kernel_args``; one that does nothing where the scenario lacks it) and the airframes'
        from uavgym.kernels import fixed_wing_attitude as kernel

        self._kernel = kernel
        gust, duration = gust_kernel_args(self.gust, n)
        heights, step_time = step_kernel_args(steps, n)
        fault, fault_rate, fault_start = fault_kernel_args(self.fault, n)
        self._per_copy = dict(gust=gust, steps=heights, fault=fault)
        self._dryden = self.turbulence if self.turbulence is not None else CalmTurbulence(n)
        self._no_noise = np.zeros((n, 6))
        model, simulated, dryden = self.spec.model, self._simulated, self._dryden
        output_limit = np.full(3, np.inf) if sc.output_limit is None else np.asarray(sc.output_limit, dtype=float)
        # the kernels' constants (:func:`uavgym.kernels.fixed_wing_attitude.step`)
        effects = (duration, step_time, steps is not None, fault_rate, fault_start, output_limit,
                   (dryden.Phi, dryden.chol, dryden.C), self.turbulence is not None)
        airframes = (
            plant.aero_constants(simulated), plant.throttle_constants(simulated), plant.inverse_inertia(simulated),
            plant.aero_constants(sc.plant), inertia_constants(sc.plant),
            np.array([model.airspeed, model.density, model.thrust]),
        )
        self._observe_constants = (effects, airframes)
        self._step_constants = (self.input_half, effects, airframes,
                                (self.spec.input_low, self.spec.input_high, OBS_SCALE, FINE_SCALE), ENVELOPE, self.dt,
                                self.substeps)
        # the kernel row (truth and measurement, :meth:`_observe`) of every copy's current state (nan before the
        # first reset): the last step's, with the copies reset since then observed anew (:meth:`after_reset`)
        self._rows = np.full((n, kernel.TRUTH_SIZE), np.nan)

    def draw_copy(self, rng: np.random.Generator, row: int) -> None:
        """The initial attitude chi1(0) (the scenario's spread), chi2(0) = 0, at the trim airspeed and altitude."""
        p = self._simulated
        chi0 = self.scenario.sample_initial_attitude(rng)[:, None]
        self.x[row] = plant.state_from_wind_angles(chi0[0], chi0[1], chi0[2], p.trim_airspeed, p.trim_altitude)[0]

    def after_reset(self, rows: np.ndarray) -> None:
        """The kernel rows of the reset copies ``rows``, observed anew (in a new array: the last step's info
        holds views of the old one)."""
        self._rows = self._rows.copy()
        self._rows[rows] = self._observe(rows)

    # ---------------------------------------------------------------- what is known

    def _observe(self, rows: np.ndarray | slice) -> np.ndarray:
        """:func:`uavgym.kernels.fixed_wing_attitude.observe` of copies ``rows`` now, (n, TRUTH_SIZE)."""
        c, dryden = self._per_copy, self._dryden
        noise = self.sensor_noise.value(self.t, rows) if self.sensor_noise is not None else self._no_noise[rows]
        out = np.empty((self.t[rows].shape[0], self._kernel.TRUTH_SIZE))
        arrays = (self.x, self.last_input, self.t, self.reference(), dryden.state, dryden.sigma, c["gust"],
                  self._sines, c["steps"], c["fault"])
        self.run_kernel(self._kernel.observe_batch, (*(a[rows] for a in arrays), noise, out), self._observe_constants)
        return out

    def output(self, rows: np.ndarray | slice) -> np.ndarray:
        """y = [sat1(chi1 + n1 + s), p + n2] (n, 6) of copies ``rows`` now (class docstring), noise included."""
        return self._rows[rows, MEASUREMENT_COLUMNS].copy()

    def observation(self, m: Measurement) -> np.ndarray:
        """Normalised flat observation (N, 18) from a measurement only (see the env docstring;
        :func:`uavgym.kernels.fixed_wing_attitude.observation`)."""
        out = np.empty((m.y.shape[0], OBS_SIZE), dtype=np.float32)
        self._kernel.observation_batch(
            np.ascontiguousarray(m.y, dtype=float), np.ascontiguousarray(m.reference, dtype=float),
            np.ascontiguousarray(m.last_input, dtype=float), self.spec.input_low, self.spec.input_high, OBS_SCALE,
            FINE_SCALE, out,
        )
        return out

    def truth(self, rows: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Hidden truth for metrics at the current time (of the copies ``rows`` only, if given; each copy's
        truth is its own, whichever others are asked for).

        ``d1`` and ``d2`` are the *lumped* disturbances the observers estimate: the plant's true rates minus
        the controllers' nominal model at the true state, d1 = chi1_dot - f1_0(chi1) - g1(chi1) chi2 and
        d2 = chi2_dot - f2_0(chi1, chi2) - g2 u (f1_0, f2_0 at the trim airspeed, density and thrust and
        gamma = 0; u the input held now), chi1_dot along the plant's x_dot by the chain rule
        (:func:`uavgym.plants.fixed_wing_attitude.wind_angle_rates`, :func:`uavgym.kernels.fixed_wing_attitude.observe`).
        """
        r = slice(None) if rows is None else np.asarray(rows, dtype=int)
        return self._truth_of(self.t[r].copy(), self.x[r].copy(), self._rows[r].copy())

    @staticmethod
    def _truth_of(t: np.ndarray, x: np.ndarray, row: np.ndarray) -> dict[str, np.ndarray]:
        """The truth dict of times ``t`` (n,), states ``x`` (n, 12) and the kernel's rows ``row`` (n, TRUTH_SIZE),
        arrays it takes over (its entries are views of them): the columns :data:`TRUTH_COLUMNS` of the rows."""
        truth = {"time": t, "state": x, "chi2": x[:, 9:12]}
        truth.update((name, row[:, columns]) for name, columns in TRUTH_COLUMNS.items())
        return truth

    # ---------------------------------------------------------------- one control period

    def period(self, command: np.ndarray, t0: np.ndarray) -> Period:
        """One control period through :func:`uavgym.kernels.fixed_wing_attitude.step` (saturation, effects, RK4, the
        Dryden filters moved on, truth, termination code, measurement and observation of the new state); the
        info adds ``output_saturated`` (the measured attitude at its limit)."""
        n, c, dryden = self.num_envs, self._per_copy, self._dryden
        reference = self.reference()
        dryden_noise, moved = dryden.compiled_period()
        x_new, applied, sat_mask = np.empty((n, 12)), np.empty((n, 3)), np.empty((n, 3), dtype=bool)
        code, row = np.empty(n, dtype=np.int64), np.empty((n, self._kernel.TRUTH_SIZE))
        obs = np.empty((n, OBS_SIZE), dtype=np.float32)
        noise = self.sensor_noise.at(self.step_count) if self.sensor_noise is not None else self._no_noise
        self.run_kernel(
            self._kernel.step,
            (self.x, command, t0, self.t, c["gust"], self._sines, c["steps"], dryden.state, dryden_noise,
             dryden.sigma, c["fault"], noise, reference, x_new, applied, sat_mask, code, moved, row, obs),
            self._step_constants,
        )
        self._rows = row
        info = self._truth_of(self.t.copy(), x_new.copy(), row)
        return Period(x_new, applied, sat_mask, code, info, obs, {"output_saturated": row[:, AT_LIMIT_COLUMNS] > 0.5})


class FixedWingAttitudeEnv(BatchEnv):
    """Fixed-wing attitude tracking under gusts, sensor faults and input/output saturation (paper 001).

    Plant (:mod:`uavgym.plants.fixed_wing_attitude`): a body-axis 6-DOF rigid aircraft (the Aerosonde coefficients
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
    :class:`~uavgym.plants.fixed_wing_attitude_model.FixedWingModel`) is the nominal model and the output limits.

    ## Reward

    The bounded two-scale reward of :mod:`uavgym.rewards` (:data:`DEFAULT_REWARD`) on the true attitude
    error e = chi1 - chi1d (rad), per-axis scale s = :data:`EXPERT_ERROR`, effort E = mean((u / u_bar_2)^2)
    of the applied moment, S = fraction of saturated axes: with q = mean_i (e_i / s_i)^2,
    b(q) = q / (1 + q) and c = [b(q) + b(q / 100^2)] / 2, ``r = 1 - (c + 0.01 E + 0.1 S) / 1.11`` in
    [0, 1] on every step alive and ``r = -1`` on the step that terminates the episode, so ending early never
    pays.

    ## Scenarios

    ``paper`` (default), ``paper-no-fault``, ``turbulence-light``, ``turbulence-moderate``,
    ``turbulence-severe``, ``randomized`` (:mod:`uavgym.scenarios.fixed_wing_attitude`, which says what is the paper's
    and what is ours).

    ## Episode end

    ``terminated`` when the state goes non-finite, |alpha| or |beta| exceeds 30 deg, the airspeed falls
    below 40 m/s, a body rate exceeds 10 rad/s or |mu| exceeds 90 deg (``info["termination"]``); ``truncated`` at the scenario's
    duration (20 s).

    ## Info

    The truth: ``time``, ``state`` (12), ``chi1`` / ``output`` (true alpha, beta, mu), ``chi2`` (true
    p, q, r), ``reference``, ``tracking_error``, ``airspeed``, ``gust`` (body axes, m/s), ``fault`` (s, rad),
    ``measured_attitude``, ``d1`` / ``d2`` (the lumped disturbances of the nominal model,
    :meth:`FixedWingAttitudeBatch.truth`), ``disturbance`` (paper 001's injected d2); after a step also
    ``applied_input``, ``commanded_input``, ``saturated``, ``output_saturated``.

    ## Arguments

    ``gym.make("uavgym/FixedWingAttitude-v0", scenario="paper", reward=None, render_mode=None)``

    :param scenario: a scenario name, a custom one as ``module:attribute`` or ``file.py:attribute``,
        or a :class:`~uavgym.scenarios.fixed_wing_attitude.FixedWingScenario`
    :param reward: reward weights (:class:`TrackingReward`)
    :param render_mode: None or ``"rgb_array"`` (:meth:`render` draws :meth:`_scene`; see :mod:`uavgym.render`)

    ``reset(seed=None, options=None)`` takes no options: ``options`` must be None or an empty dict (anything
    else raises a ValueError naming it, before the env changes).
    """

    batch_type = FixedWingAttitudeBatch
    headline_metric = "rmse_rad"
    """The :meth:`episode_metrics` key the learned-vs-model-based comparison is about: attitude RMSE over alpha, beta, mu (paper 001's comparison)."""

    def __init__(self, scenario: str | FixedWingScenario = "paper", reward: TrackingReward | None = None,
                 render_mode: str | None = None) -> None:
        super().__init__(get_scenario(scenario), reward, render_mode)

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
