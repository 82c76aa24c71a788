"""``uavgym/SlungLoad-v0``: quadrotor slung-load transport with a force-vector input (paper 004)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from uavgym import metrics
from uavgym.control import ControlSpec, Measurement
from uavgym.effects.disturbances import SinusoidalDisturbanceState, with_step
from uavgym.effects.noise import MeasurementNoiseState
from uavgym.effects.saturation import saturate_about
from uavgym.envs.base import BatchEnv
from uavgym.envs.batch import Period, PlantBatch
from uavgym.plants import slung_load as plant
from uavgym.render import Scene, rotation_to
from uavgym.rewards import TrackingReward
from uavgym.scaling import fine_error
from uavgym.scenarios.slung_load import SlungLoadScenario, get_scenario

OBS_POSITION = 1.0
"""Position-error scale of the observation (m)."""
OBS_VELOCITY = 2.0
"""Velocity scale of the observation (m/s)."""
OBS_ANGLE = 0.5
"""Swing-angle scale of the observation (rad)."""
OBS_RATE = 2.0
"""Swing-rate scale of the observation (rad/s)."""
OBS_ACCELERATION = 1.0
"""Reference-acceleration scale of the observation (m/s^2)."""
OBS_SIZE = 24
"""Length of the flat observation."""

POSITION_BAND = 0.02
"""Position settling band (m, every axis): our choice (2 cm, as in a check of the reconstructed law (49))."""
SWING_BAND = float(np.deg2rad(0.5))
"""Swing settling band (rad, |alpha| and |beta|): our choice, 0.5 deg (as in that check)."""

EXPERT_ERROR = (0.0007, 0.00046, 0.00028, 0.00019, 0.00024)
"""The paper's expert's steady-state RMS errors on ``randomized`` (t >= 10 s, calibration seeds 500-504:
``python benchmarks/error_scales.py``): quadrotor position x, y, z and payload offset rho_x, rho_y (m). The
reward's error scale and the scale of the fine error in the observation."""

DEFAULT_REWARD = TrackingReward(error_scale=EXPERT_ERROR)
"""The slung-load env's reward weights (:mod:`uavgym.rewards`) on e = [p_Q - p_Qd, rho_x, rho_y] (m; rho the
payload's horizontal offset from hanging straight down), scale :data:`EXPERT_ERROR`: the millimetres the
expert holds are where the reward changes most."""

TERMINATION_REASONS = {
    1: "non-finite state (the simulation diverged)",
    2: "payload left the lower hemisphere (|alpha| or |beta| >= pi/2, Assumption 2)",
    3: f"swing rate beyond {plant.MAX_SWING_RATE} rad/s",
    4: f"quadrotor more than {plant.MAX_POSITION_ERROR} m from its reference",
}


class SlungLoadBatch(PlantBatch):
    """N copies of the quadrotor slung-load system in one scenario, stepped together (the env's core).

    Per control period the command U1 is saturated (:func:`uavgym.effects.saturation.saturate_about`, around the
    middle of each input's range) and held, the disturbance is sampled at the period's start and held
    (zero-order hold of both), and RK4 sub-steps integrate the model of :mod:`uavgym.plants.slung_load`
    (:func:`uavgym.kernels.slung_load.integrate`) with each copy's own payload mass and cable length. The
    reward scores e = [p_Q - p_Qd, rho_x, rho_y] (:meth:`scored_error`).
    """

    scenario_type = SlungLoadScenario
    termination_reasons = TERMINATION_REASONS
    default_reward = DEFAULT_REWARD
    state_size = 10
    drawn = ("x", "load_mass", "cable_length")
    disturbance_channels = 3

    @property
    def params(self) -> plant.SlungLoadParams:
        """The plant as simulated (the scenario's ``plant``, the controllers' model, with its quadrotor mass
        times ``quad_mass_factor``)."""
        return self._simulated

    def control_spec(self) -> ControlSpec:
        p = self.scenario.plant  # the nominal plant the controllers are told (spec.model)
        return ControlSpec(
            dt=self.dt, input_low=p.input_low.copy(), input_high=p.input_high.copy(), model=p,
            input_names=plant.INPUT_NAMES, observe=self.observation, observation_size=OBS_SIZE,
        )

    def setup(self) -> None:
        sc, p, n = self.scenario, self.scenario.plant, self.num_envs
        self._simulated = sc.simulated_plant()
        self.input_trim = self.input_rest = p.trim
        self.load_mass = np.full(n, p.load_mass)
        self.cable_length = np.full(n, p.cable_length)
        self.disturbance = with_step(
            SinusoidalDisturbanceState(sc.disturbance, n) if sc.disturbance is not None else None, sc.step_disturbance, n,
        )
        self.noise = MeasurementNoiseState(sc.measurement_noise, n) if sc.measurement_noise is not None else None
        self._fine_scale = np.asarray(EXPERT_ERROR)
        self._obs_scale = np.repeat(
            [OBS_POSITION, OBS_VELOCITY, OBS_ANGLE, OBS_RATE, OBS_VELOCITY, OBS_ACCELERATION], [3, 3, 2, 2, 3, 3]
        )

    def draw_copy(self, rng: np.random.Generator, row: int) -> None:
        """Initial state, payload mass, cable length
        (:meth:`~uavgym.scenarios.slung_load.SlungLoadScenario.sample_start`); the disturbance and the
        measurement noise draw after these."""
        self.x[row], self.load_mass[row], self.cable_length[row] = self.scenario.sample_start(rng)

    def observation(self, m: Measurement) -> np.ndarray:
        """Normalised flat observation (N, 24) built from a measurement (see the env docstring)."""
        ref = m.reference
        y = m.y
        err = y[:, :3] - ref[:, 0]
        raw = np.concatenate([err, y[:, 5:8] - ref[:, 1], y[:, 3:5], y[:, 8:10], ref[:, 1], ref[:, 2]], axis=1)
        u = self.spec.normalize(m.last_input)
        # the payload offset to first order in the swing: rho_xy ~ l [alpha, beta] (nominal l)
        fine = fine_error(np.concatenate([err, self.params.cable_length * y[:, 3:5]], axis=1), self._fine_scale)
        return np.concatenate([raw / self._obs_scale, u, fine], axis=1).astype(np.float32)

    def truth(self, rows: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Hidden truth for metrics at the current time (of the copies ``rows`` only, if given)."""
        r = slice(None) if rows is None else np.asarray(rows, dtype=int)
        x, t, ref = self.x[r], self.t[r], self.reference(rows)[:, 0]
        m, l = self.load_mass[r], self.cable_length[r]
        return {
            "time": t.copy(), "state": x.copy(), "reference": ref.copy(), "tracking_error": x[:, :3] - ref,
            "swing": x[:, 3:5].copy(), "load_position": plant.load_position(x, l),
            "swing_energy": plant.swing_energy(x, m, l, self.params.gravity),
            "disturbance": self.disturbance_value(self.t)[r],
        }

    def scored_error(self, info: Mapping[str, np.ndarray]) -> np.ndarray:
        """e = [p_Q - p_Qd, rho_x, rho_y] (m): the position error and the payload's horizontal offset rho = l q_xy."""
        return np.concatenate([info["tracking_error"], info["load_position"][:, :2] - info["state"][:, :2]], axis=1)

    def period(self, command: np.ndarray, t0: np.ndarray) -> Period:
        """Saturate, integrate with U1 and d held (:func:`uavgym.kernels.slung_load.integrate`), check the
        envelope; ``cable_tension``: h at the period's start (N)."""
        from uavgym.kernels import slung_load as kernel

        applied, saturated = saturate_about(command, self.input_center, self.input_half)
        w = self.disturbance_value(t0)
        p, m, l = self.params, self.load_mass, self.cable_length
        with np.errstate(all="ignore"):  # a diverging copy's tension is inf or nan, quietly (as its state is)
            tension = plant.cable_tension(self.x, applied, w, p.quad_mass, m, l)
        x_new = np.empty_like(self.x)
        self.run_kernel(kernel.integrate, (self.x, np.ascontiguousarray(applied), np.ascontiguousarray(w), m, l, x_new),
                        (p.quad_mass, p.gravity, self.dt, self.substeps))
        finite = np.isfinite(x_new).all(axis=1)
        size, err_size = np.abs(x_new), np.abs(x_new[:, :3] - self.reference()[:, 0])
        if not finite.all():  # nan compares False: count it as out of range
            size, err_size = np.nan_to_num(size, nan=np.inf), np.nan_to_num(err_size, nan=np.inf)
        hemisphere = (size[:, 3:5] >= 0.5 * np.pi).any(axis=1)
        fast = (size[:, 8:10] > plant.MAX_SWING_RATE).any(axis=1)
        far = err_size.max(axis=1) > plant.MAX_POSITION_ERROR
        code = np.where(finite, np.where(hemisphere, 2, np.where(fast, 3, np.where(far, 4, 0))), 1)
        return Period(x_new, applied, saturated, code, extra={"cable_tension": tension})


class SlungLoadEnv(BatchEnv):
    """Quadrotor slung-load transport: a quadrotor position loop driven by the force vector U1 carries a
    point-mass payload on a rigid massless cable under a force disturbance (paper 004).

    Plant (:mod:`uavgym.plants.slung_load`): the 5-coordinate model n = [x, y, z, alpha, beta] of the paper's
    (1)-(10) as reconstructed (docs/MODELS.md, paper 004), integrated in closed form; parameters ours
    (m_Q = 1 kg, m_L = 0.2 kg, l = 1 m). The task is to bring the quadrotor to (or along) its reference with
    the payload's swing suppressed.

    ## Action space

    ``Box(-1, 1, (3,), float32)``: the normalised force U1 = [u_x, u_y, u_z], mapped affinely onto
    ``[low, high]`` = ([-5.88, -5.88, 0], [5.88, 5.88, 23.52]) N (our limits: |u_x|, |u_y| <= 0.5 (m_Q + m_L) g,
    u_z <= 2 (m_Q + m_L) g); a = [0, 0, 0] is the hover force. Actions outside [-1, 1], non-finite or of
    the wrong shape raise.

    ## Observation space

    ``Box(-inf, inf, (24,), float32)``, built only from the measurement (the vehicle's position and
    velocity, the cable's swing angles and rates, measured exactly: our choice) and the reference:

    | index | quantity | scale |
    |---|---|---|
    | 0-2 | position error p_Q - p_Qd | / 1 m |
    | 3-5 | velocity error V_Q - p_Qd' | / 2 m/s |
    | 6-7 | swing angles alpha, beta | / 0.5 rad |
    | 8-9 | swing rates | / 2 rad/s |
    | 10-12 | reference velocity | / 2 m/s |
    | 13-15 | reference acceleration | / 1 m/s^2 |
    | 16-18 | U1 applied over the last period, normalised like the action | |
    | 19-21 | fine position error asinh((p_Q - p_Qd) / s) | s = the first three of :data:`EXPERT_ERROR` (m) |
    | 22-23 | fine payload offset asinh(l [alpha, beta] / s), l the nominal cable length | s = the last two of :data:`EXPERT_ERROR` (m) |

    l [alpha, beta] is the payload's horizontal offset rho to first order in the swing.

    Controllers get the same information as a :class:`uavgym.control.Measurement` through
    ``env.unwrapped.measurement`` (``y`` is the 10-entry state, ``reference`` is p_Qd with two
    derivatives); ``control_spec.model`` is the nominal :class:`~uavgym.plants.slung_load.SlungLoadParams`.

    ## Reward

    The bounded two-scale reward of :mod:`uavgym.rewards` (:data:`DEFAULT_REWARD`) on the true
    e = [p_Q - p_Qd, rho_x, rho_y] (m; rho = l q_xy with the copy's own l, the payload's horizontal offset
    from the quadrotor), per-axis scale s = :data:`EXPERT_ERROR`, effort
    E = mean(((U1 - trim) / half range)^2) of the applied force, S = fraction of saturated channels: with
    q = mean_i (e_i / s_i)^2, b(q) = q / (1 + q) and c = [b(q) + b(q / 100^2)] / 2,
    ``r = 1 - (c + 0.01 E + 0.1 S) / 1.11`` in [0, 1] on every step alive and ``r = -1`` on the step that
    terminates the episode, so ending early never pays.

    ## Scenarios

    ``paper`` (default), ``nominal``, ``track``, ``randomized`` (:mod:`uavgym.scenarios.slung_load`, which
    says what is the paper's and what is ours).

    ## Episode end

    ``terminated`` when the state goes non-finite, the payload leaves the lower hemisphere (|alpha| or
    |beta| >= pi/2, Assumption 2), a swing rate exceeds 50 rad/s, or the quadrotor is more than 20 m from
    its reference (``info["termination"]`` says which); ``truncated`` at the scenario's duration.

    ## Info

    ``time``, ``state`` (true), ``reference`` (p_Qd), ``tracking_error`` (p_Q - p_Qd, m), ``swing``
    (alpha, beta), ``load_position`` (m), ``swing_energy`` (the payload's energy relative to the quadrotor,
    J), ``disturbance`` (true d held over the next period, N); after a step also ``applied_input``,
    ``commanded_input``, ``saturated`` and ``cable_tension`` (N).

    ## Arguments

    ``gym.make("uavgym/SlungLoad-v0", scenario="paper", reward=None, render_mode=None)``

    :param scenario: a scenario name, a custom one as ``module:attribute`` or ``file.py:attribute``,
        or a :class:`~uavgym.scenarios.slung_load.SlungLoadScenario`
    :param reward: reward weights (:class:`TrackingReward`); :data:`DEFAULT_REWARD` by default
    :param render_mode: None or ``"rgb_array"`` (:meth:`render` draws :meth:`_scene`; see :mod:`uavgym.render`)

    ``reset(seed=None, options=None)`` takes no options: ``options`` must be None or an empty dict (anything
    else raises a ValueError naming it, before the env changes).
    """

    batch_type = SlungLoadBatch
    headline_metric = "steady_rms_m"
    """The :meth:`episode_metrics` key the learned-vs-model-based comparison is about: steady-state position RMS (paper 004's tracking comparison)."""

    def __init__(self, scenario: str | SlungLoadScenario = "paper", reward: TrackingReward | None = None,
                 render_mode: str | None = None) -> None:
        super().__init__(get_scenario(scenario), reward, render_mode)

    def _scene(self, truth: Mapping[str, Any], last_input: np.ndarray) -> Scene:
        """The quadrotor at its position, tilted along the force U1 it applied last (the model has no
        attitude), the cable and payload, the reference position in orange; the errors: position (m) and
        the payload's horizontal offset from the quadrotor (m)."""
        position, load = truth["state"][:3], truth["load_position"]
        return Scene(
            body="quadrotor",
            attitude=rotation_to(last_input),
            position=position,
            reference_position=truth["reference"],
            load_position=load,
            errors=np.concatenate([truth["tracking_error"], (load - position)[:2]]),
            progress=truth["time"] / self.scenario.duration,
        )

    def episode_metrics(self, trajectory: dict[str, Any]) -> dict[str, float]:
        """Paper 004's metrics of one recorded episode (:func:`uavgym.rollout.rollout`), SI units.

        - ``peak_swing_rad``: :func:`~uavgym.metrics.peak_swing_angle`, the largest angle between the cable
          and the vertical over the run
        - ``swing_settling_s``: :func:`~uavgym.metrics.settling_time` of (alpha, beta), band
          :data:`SWING_BAND` (0.5 deg)
        - ``position_settling_s``: the same for the position error, band :data:`POSITION_BAND` (2 cm)
        - ``rmse_x_m``, ``rmse_y_m``, ``rmse_z_m``: :func:`~uavgym.metrics.rmse_per_axis` over the run
        - ``steady_rms_m``: :func:`~uavgym.metrics.steady_state_rms` of the position error from
          ``steady_state_from``
        - ``residual_energy_j``: mean payload swing energy over t >= ``steady_state_from``
        - ``saturation_pct``, ``diverged``
        """
        sc = self.scenario
        t, e = np.asarray(trajectory["time"]), np.asarray(trajectory["tracking_error"])
        swing = np.asarray(trajectory["swing"])
        out: dict[str, float] = {}
        ended = trajectory["termination"] is not None
        window = t >= sc.steady_state_from
        out["peak_swing_rad"] = metrics.peak_swing_angle(swing[:, 0], swing[:, 1])
        out["swing_settling_s"] = metrics.settling_time(t, swing, band=SWING_BAND)
        out["position_settling_s"] = metrics.settling_time(t, e, band=POSITION_BAND)
        rmse = metrics.rmse_per_axis(e)
        out.update(rmse_x_m=rmse[0], rmse_y_m=rmse[1], rmse_z_m=rmse[2])
        ok = not ended and np.any(window)
        out["steady_rms_m"] = metrics.steady_state_rms(t, e, sc.steady_state_from) if ok else float("inf")
        energy = np.asarray(trajectory["swing_energy"])
        out["residual_energy_j"] = float(np.mean(energy[window])) if ok else float("inf")
        out["saturation_pct"] = 100.0 * metrics.saturation_occurrence(trajectory["saturated"]).fraction
        out["diverged"] = float(ended)
        return {k: float(v) for k, v in out.items()}
