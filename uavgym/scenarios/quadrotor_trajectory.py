"""Scenarios of the 6-DOF quadrotor trajectory-tracking plant (paper 003).

What is the paper's and what is ours:

- ``paper``: reference x_d = sin 2t, y_d = cos 2t, z_d = 0.2 t + 5 (m), psi_d = 0, and the lumped
  disturbance D = 0.5 sin t + 0.5 sin^3 t + 0.5 cos^3 t + 0.001 e^-t on every channel d1..d6 (m/s^2 on
  the translational, rad/s^2 on the rotational channels) are the paper's (docs/MODELS.md, paper 003). The
  initial state is the paper's "[0.5, 1.4, -0.4, 0, 0, 10 pi]" read as position (0.5, 1.4, -0.4) m,
  phi = theta = 0 and **psi(0) = pi/10 rad (our reading)**: taken literally, 10 pi rad is five full turns,
  which as an angle equals 0 but as an unwrapped yaw error would make every controller spin five times;
  the paper's RMSE_psi of 0.0135 rad fits neither a 31 rad error nor a vanishing one better than the
  18-degree offset pi/10 (docs/MODELS.md, paper 003). Velocities and rates start at zero (ours).
  The 20 s duration, the 5 ms control period and the RK4 step of one control period are **ours** (the paper gives none).
- ``paper-nominal``: ``paper`` without disturbance (the paper's "normal conditions").
- ``randomized`` (**ours**, for learning): a family of helices around the paper's: x/y amplitude x U(0.5,
  1.2), angular frequency x U(0.5, 1.1), a common phase shift U(0, 2 pi), climb rate x U(-1, 1.5), a
  constant yaw reference U(-0.5, 0.5) rad; initial position the paper's +- 1 m and attitude +- 0.1 rad per
  axis; the paper's disturbance with per-channel gain U(0, 1.5), frequency factor U(0.5, 2) and phase
  U(0, 2 pi); and the plant's mass x U(0.8, 1.2) and inertia x U(0.8, 1.2) per axis while the controllers
  keep the nominal model (model mismatch).

``steady_state_from`` = 6 s is the paper's predefined-time bound T_c' < 2 T_c with its T_c = 3 s; the
Table-1 metrics (RMSE, SDTE) are computed over t >= that (our reading: the paper's initial z error of
5.4 m alone would give an RMSE_z far above its 0.0498 m over a whole run).

Held-out perturbations (:func:`perturbed`, :mod:`uavgym.perturbations`): ``mass+30`` / ``mass-30`` scale the
plant's mass and inertia by 1.3 / 0.7; ``step-disturbance`` adds 0.5 (half the peak of D, which is 1) on
every channel d1..d6 (m/s^2, rad/s^2) at 40 % of the duration (8 s of 20 s); ``fast-disturbance`` makes D
2.5x faster (its frequencies x 2.5, its decay time / 2.5) and 1.5x larger; ``sensor-noise`` puts
:data:`SENSOR_NOISE` on the measured state.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from uavgym import perturbations as pert
from uavgym.effects.disturbances import PowerSinusoidSum, StepDisturbance
from uavgym.plants.quadrotor_trajectory import QuadrotorParams
from uavgym.references import RampSinusoid
from uavgym.scenarios import check_measurement_noise, draw_scale, lookup
from uavgym.validation import require_nonnegative, require_positive, require_scale_range


MEASURED_OUTPUTS = ("x", "y", "z", "phi", "theta", "psi", "x_dot", "y_dot", "z_dot", "phi_dot", "theta_dot",
                    "psi_dot")
"""The measured outputs y (the state), in order."""

SENSOR_NOISE = ((pert.POSITION_NOISE,) * 3 + (pert.ANGLE_NOISE,) * 3 + (pert.VELOCITY_NOISE,) * 3
                + (pert.RATE_NOISE,) * 3)
"""``sensor-noise``: RTK GNSS position (0.01 m) and velocity (0.05 m/s), 0.1 deg on the attitude, 0.05 deg/s
on the Euler rates (:mod:`uavgym.perturbations`)."""

STEP_DISTURBANCE = 0.5
"""``step-disturbance`` height on every channel (m/s^2, rad/s^2): half the peak of paper 003's D (max of
0.5 sin t + 0.5 sin^3 t + 0.5 cos^3 t is 1)."""


@dataclass(frozen=True)
class TrajectoryScenario:
    """One experiment on the 6-DOF plant.

    :param name: registry key
    :param description: one line for docs and tables
    :param reference: [x_d, y_d, z_d, psi_d](t) (m, rad) with derivatives
    :param disturbance: d1..d6 (m/s^2, rad/s^2), or None
    :param duration: episode length (s)
    :param control_period: controller/agent sample time (s); the rotor thrusts are held over it
    :param physics_step: RK4 step (s); must divide ``control_period``
    :param initial_position: nominal position at t = 0 (m)
    :param initial_attitude: nominal [phi, theta, psi] at t = 0 (rad)
    :param initial_position_spread: half-width of the uniform spread around ``initial_position`` (m)
    :param initial_attitude_spread: half-width of the uniform spread around ``initial_attitude`` (rad)
    :param reference_amplitude_scale: (lo, hi): x/y amplitudes times one U(lo, hi) per episode
    :param reference_frequency_scale: (lo, hi): x/y angular frequencies times one U(lo, hi) per episode
    :param reference_random_phase: add one U(0, 2 pi) phase to x and y per episode
    :param reference_slope_scale: (lo, hi): the climb rate times U(lo, hi) per episode
    :param reference_yaw_offset_spread: psi_d gets a constant U(-a, a) (rad) per episode
    :param mass_scale: (lo, hi): the plant's mass is the nominal times U(lo, hi) per episode
    :param inertia_scale: (lo, hi): the plant's inertia is the nominal times U(lo, hi) per axis and episode
    :param steady_state_from: start (s) of the window of the Table-1 metrics
    :param measurement_noise: standard deviation of white Gaussian noise on each measured output (the 12
        state entries, :data:`MEASURED_OUTPUTS`; m, rad, m/s, rad/s), or None for exact measurements
    :param step_disturbance: a step on d1..d6 (m/s^2, rad/s^2) added to ``disturbance``, or None
    :param plant: the plant's nominal parameters (:class:`~uavgym.plants.quadrotor_trajectory.QuadrotorParams`);
        the controllers are given these as their model
    """

    name: str
    description: str
    reference: RampSinusoid
    disturbance: PowerSinusoidSum | None
    duration: float = 20.0
    control_period: float = 0.005
    physics_step: float = 0.005
    initial_position: tuple[float, float, float] = (0.5, 1.4, -0.4)
    initial_attitude: tuple[float, float, float] = (0.0, 0.0, np.pi / 10)
    initial_position_spread: float = 0.0
    initial_attitude_spread: float = 0.0
    reference_amplitude_scale: tuple[float, float] = (1.0, 1.0)
    reference_frequency_scale: tuple[float, float] = (1.0, 1.0)
    reference_random_phase: bool = False
    reference_slope_scale: tuple[float, float] = (1.0, 1.0)
    reference_yaw_offset_spread: float = 0.0
    mass_scale: tuple[float, float] = (1.0, 1.0)
    inertia_scale: tuple[float, float] = (1.0, 1.0)
    steady_state_from: float = 6.0
    measurement_noise: tuple[float, ...] | None = None
    step_disturbance: StepDisturbance | None = None
    plant: QuadrotorParams = QuadrotorParams()

    def __post_init__(self) -> None:
        if not isinstance(self.plant, QuadrotorParams):
            raise TypeError(f"plant must be a QuadrotorParams, got {type(self.plant).__name__}")
        require_positive("duration (s)", self.duration)
        require_positive("control_period (s)", self.control_period)
        require_positive("physics_step (s)", self.physics_step)
        if self.reference.channels != 4:
            raise ValueError(f"the reference must have 4 channels [x, y, z, psi], got {self.reference.channels}")
        if self.disturbance is not None and self.disturbance.channels != 6:
            raise ValueError(f"the disturbance must have 6 channels d1..d6, got {self.disturbance.channels}")
        for name in ("mass_scale", "inertia_scale"):
            require_scale_range(name, getattr(self, name), strict=True)
        for name in ("reference_amplitude_scale", "reference_frequency_scale"):
            require_scale_range(name, getattr(self, name))
        require_scale_range("reference_slope_scale", self.reference_slope_scale, low=None)
        for name in ("initial_position_spread", "initial_attitude_spread", "reference_yaw_offset_spread"):
            require_nonnegative(name, getattr(self, name))
        if not 0 <= self.steady_state_from < self.duration:
            raise ValueError(f"steady_state_from must lie in [0, duration), got {self.steady_state_from!r}")
        check_measurement_noise(self.measurement_noise, MEASURED_OUTPUTS)
        if self.step_disturbance is not None and self.step_disturbance.channels != 6:
            raise ValueError(f"step_disturbance must have 6 channels d1..d6, got {self.step_disturbance.channels}")

    @property
    def num_steps(self) -> int:
        """Control steps in one episode."""
        return int(round(self.duration / self.control_period))

    def sample_initial_state(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's x(0) = [position, attitude, 0, 0], shape (12,)."""
        pos = np.asarray(self.initial_position, dtype=float)
        att = np.asarray(self.initial_attitude, dtype=float)
        if self.initial_position_spread > 0:
            pos = pos + rng.uniform(-self.initial_position_spread, self.initial_position_spread, 3)
        if self.initial_attitude_spread > 0:
            att = att + rng.uniform(-self.initial_attitude_spread, self.initial_attitude_spread, 3)
        return np.concatenate([pos, att, np.zeros(6)])

    def sample_reference(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's reference parameters (5, 4) (layout of :meth:`RampSinusoid.params`)."""
        p = self.reference.params()
        if self.reference_amplitude_scale != (1.0, 1.0):
            p[0, :2] *= rng.uniform(*self.reference_amplitude_scale)
        if self.reference_frequency_scale != (1.0, 1.0):
            p[1, :2] *= rng.uniform(*self.reference_frequency_scale)
        if self.reference_random_phase:
            p[2, :2] += rng.uniform(0.0, 2.0 * np.pi)
        if self.reference_slope_scale != (1.0, 1.0):
            p[4, 2] *= rng.uniform(*self.reference_slope_scale)
        if self.reference_yaw_offset_spread > 0:
            p[3, 3] += rng.uniform(-self.reference_yaw_offset_spread, self.reference_yaw_offset_spread)
        return p

    def sample_model_scale(self, rng: np.random.Generator) -> tuple[float, np.ndarray]:
        """One copy's factors on the plant's mass (scalar) and inertia (3,) (no draw for a fixed factor)."""
        return draw_scale(rng, self.mass_scale), draw_scale(rng, self.inertia_scale, 3)


PAPER_REFERENCE = RampSinusoid(
    amplitude=(1.0, 1.0, 0.0, 0.0),
    frequency=(2.0, 2.0, 0.0, 0.0),
    phase=(0.0, np.pi / 2, 0.0, 0.0),
    offset=(0.0, 0.0, 5.0, 0.0),
    slope=(0.0, 0.0, 0.2, 0.0),
)
"""x_d = sin 2t, y_d = cos 2t = sin(2t + pi/2), z_d = 0.2 t + 5, psi_d = 0 (paper 003)."""

PAPER_DISTURBANCE = PowerSinusoidSum(
    amplitude=(0.5, 0.5, 0.5),
    frequency=(1.0, 1.0, 1.0),
    phase=(0.0, 0.0, np.pi / 2),
    power=(1, 3, 3),
    channels=6,
    decay_amplitude=0.001,
    decay_time=1.0,
)
"""D = 0.5 sin t + 0.5 sin^3 t + 0.5 cos^3 t + 0.001 e^-t on each of d1..d6 (paper 003)."""

SCENARIOS: dict[str, TrajectoryScenario] = {
    s.name: s
    for s in (
        TrajectoryScenario(
            name="paper",
            description="paper 003: helix sin 2t, cos 2t, 0.2t + 5, psi_d = 0, lumped disturbance D on every channel",
            reference=PAPER_REFERENCE,
            disturbance=PAPER_DISTURBANCE,
        ),
        TrajectoryScenario(
            name="paper-nominal",
            description="paper 003 'normal conditions': the paper's helix and initial state, no disturbance",
            reference=PAPER_REFERENCE,
            disturbance=None,
        ),
        TrajectoryScenario(
            name="randomized",
            description="ours: random helix, initial state, disturbance gain/frequency/phase, mass and inertia x U(0.8, 1.2)",
            reference=PAPER_REFERENCE,
            disturbance=replace(
                PAPER_DISTURBANCE,
                gain_scale=(0.0, 1.5),
                frequency_scale=(0.5, 2.0),
                random_phase=True,
            ),
            initial_position_spread=1.0,
            initial_attitude_spread=0.1,
            reference_amplitude_scale=(0.5, 1.2),
            reference_frequency_scale=(0.5, 1.1),
            reference_random_phase=True,
            reference_slope_scale=(-1.0, 1.5),
            reference_yaw_offset_spread=0.5,
            mass_scale=(0.8, 1.2),
            inertia_scale=(0.8, 1.2),
        ),
    )
}


# The held-out perturbations of this plant (:func:`uavgym.perturbations.perturb` calls these; module docstring).


def mass_changes(scenario: TrajectoryScenario, factor: float) -> dict[str, Any]:
    """``mass+30`` / ``mass-30``: the simulated mass and inertia x ``factor``."""
    return dict(mass_scale=pert.scaled_range(scenario.mass_scale, factor),
                inertia_scale=pert.scaled_range(scenario.inertia_scale, factor))


def step_heights(scenario: TrajectoryScenario) -> tuple[float, ...]:
    """``step-disturbance``: :data:`STEP_DISTURBANCE` on each of d1..d6."""
    return (STEP_DISTURBANCE,) * 6


def fast_changes(scenario: TrajectoryScenario) -> dict[str, Any] | None:
    """``fast-disturbance``: the disturbance's sinusoids and decay faster and larger (None without one)."""
    d = scenario.disturbance
    if d is None:
        return None
    return dict(disturbance=replace(
        d,
        amplitude=tuple(pert.FAST_AMPLITUDE * a for a in d.amplitude),
        frequency=tuple(pert.FAST_FREQUENCY * w for w in d.frequency),
        decay_amplitude=pert.FAST_AMPLITUDE * d.decay_amplitude,
        decay_time=d.decay_time / pert.FAST_FREQUENCY,
    ))


def sensor_noise(scenario: TrajectoryScenario) -> tuple[float, ...]:
    """``sensor-noise``: :data:`SENSOR_NOISE`."""
    return SENSOR_NOISE


def get_scenario(name: str | TrajectoryScenario) -> TrajectoryScenario:
    """The named scenario (or a scenario object passed through); a KeyError lists the names."""
    if isinstance(name, TrajectoryScenario):
        return name
    return lookup(SCENARIOS, name, "QuadrotorTrajectory")
