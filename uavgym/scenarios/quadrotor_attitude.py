"""Scenarios of the quadrotor-attitude plant (paper 000).

What is the paper's and what is ours:

- ``paper``: reference Theta_d = [0.2 sin(pi t/3), 0, 0] rad and disturbances
  d = [0.5 sin t, 0.3 cos 0.5t, 0.4 sin 0.8t] N m are the paper's. The initial state
  Theta(0) = [0.1, 0.05, -0.05] rad, omega(0) = 0 is **our choice** (the paper reports an initial transient
  and a settling time but gives no initial state; docs/MODELS.md, paper 000), and so is the 20 s
  duration.
- ``paper-step``: the paper's platform test tracks "a step-like change in the roll angle"; **our** reading
  is a 0.2 rad roll step at t = 1 s along a 0.3 s minimum-jerk rise (peak rate 1.25 rad/s, peak acceleration 12.8 rad/s^2, inside what tau_bar allows), from rest at zero attitude, with the
  paper's disturbances.
- ``nominal``: ``paper`` without disturbances.
- ``randomized`` (**ours**, for learning): initial attitude ``paper`` +- 0.15 rad and rates +- 0.3 rad/s
  (uniform per axis), disturbance amplitudes x U(0.5, 1.3) (so at most 0.65 N m, inside tau_bar), frequencies x U(0.5, 1.5), phases U(0, 2 pi),
  and the plant's inertia x U(0.8, 1.2) per axis while the controllers keep the nominal J (model mismatch).

Held-out perturbations (:func:`perturbed`, :mod:`uavgym.perturbations`): ``mass+30`` / ``mass-30`` scale the
plant's inertia J by 1.3 / 0.7 (this plant has no mass); ``step-disturbance`` adds a torque step of half the
paper's amplitudes, (0.25, 0.15, 0.2) N m, at 40 % of the duration (8 s of 20 s); ``fast-disturbance`` makes
the sinusoids 2.5x faster and 1.5x larger; ``sensor-noise`` puts :data:`SENSOR_NOISE` on the measured attitude
and rates.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from uavgym import perturbations as pert
from uavgym.effects.disturbances import SinusoidalDisturbance, StepDisturbance
from uavgym.plants.quadrotor_attitude import AttitudeParams
from uavgym.references import Sinusoid, SmoothStep
from uavgym.scenarios import check_measurement_noise, draw_scale, lookup
from uavgym.validation import require_nonnegative, require_positive, require_scale_range


MEASURED_OUTPUTS = ("phi", "theta", "psi", "p", "q", "r")
"""The measured outputs y, in order."""

SENSOR_NOISE = (pert.ANGLE_NOISE,) * 3 + (pert.RATE_NOISE,) * 3
"""``sensor-noise``: 0.1 deg on the attitude estimate, 0.05 deg/s on the gyros (:mod:`uavgym.perturbations`)."""


@dataclass(frozen=True)
class AttitudeScenario:
    """One experiment on the attitude plant.

    :param name: registry key
    :param description: one line for docs and tables
    :param reference: Theta_d(t) with derivatives (rad)
    :param disturbance: d_tau(t) (N m), or None
    :param duration: episode length (s)
    :param control_period: controller/agent sample time (s); the input is held over it
    :param physics_step: RK4 step (s); must divide ``control_period``
    :param initial_attitude: nominal Theta(0) (rad)
    :param initial_rate: nominal omega(0) (rad/s)
    :param initial_attitude_spread: half-width of the uniform spread around ``initial_attitude`` (rad)
    :param initial_rate_spread: half-width of the uniform spread around ``initial_rate`` (rad/s)
    :param inertia_scale: (lo, hi): the plant's J is the nominal times U(lo, hi) per axis and episode; the
        controllers keep the nominal model, so this is model mismatch
    :param steady_state_from: start of the window (s) over which steady-state metrics are computed
    :param measurement_noise: standard deviation of white Gaussian noise on each measured output
        [phi, theta, psi (rad), p, q, r (rad/s)], or None for exact measurements
    :param step_disturbance: a torque step (N m) added to ``disturbance``, or None
    :param plant: the plant's parameters (nominal inertia J and torque limit tau_bar); the controllers are
        given these as their model (:class:`~uavgym.plants.quadrotor_attitude.AttitudeParams`)
    """

    name: str
    description: str
    reference: Sinusoid | SmoothStep
    disturbance: SinusoidalDisturbance | None
    duration: float = 20.0
    control_period: float = 0.01
    physics_step: float = 0.005
    initial_attitude: tuple[float, float, float] = (0.1, 0.05, -0.05)
    initial_rate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    initial_attitude_spread: float = 0.0
    initial_rate_spread: float = 0.0
    inertia_scale: tuple[float, float] = (1.0, 1.0)
    steady_state_from: float = 5.0
    measurement_noise: tuple[float, ...] | None = None
    step_disturbance: StepDisturbance | None = None
    plant: AttitudeParams = AttitudeParams()

    def __post_init__(self) -> None:
        if not isinstance(self.plant, AttitudeParams):
            raise TypeError(f"plant must be an AttitudeParams, got {type(self.plant).__name__}")
        require_positive("duration (s)", self.duration)
        require_positive("control_period (s)", self.control_period)
        require_positive("physics_step (s)", self.physics_step)
        require_scale_range("inertia_scale", self.inertia_scale, strict=True)
        require_nonnegative("initial_attitude_spread (rad)", self.initial_attitude_spread)
        require_nonnegative("initial_rate_spread (rad/s)", self.initial_rate_spread)
        check_measurement_noise(self.measurement_noise, MEASURED_OUTPUTS)
        if self.step_disturbance is not None and self.step_disturbance.channels != 3:
            raise ValueError(f"step_disturbance must have 3 channels (N m), got {self.step_disturbance.channels}")

    @property
    def num_steps(self) -> int:
        """Control steps in one episode."""
        return int(round(self.duration / self.control_period))

    def sample_initial_state(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's x(0) = [Theta(0), omega(0)], shape (6,)."""
        att = np.asarray(self.initial_attitude, dtype=float)
        rate = np.asarray(self.initial_rate, dtype=float)
        if self.initial_attitude_spread > 0:
            att = att + rng.uniform(-self.initial_attitude_spread, self.initial_attitude_spread, 3)
        if self.initial_rate_spread > 0:
            rate = rate + rng.uniform(-self.initial_rate_spread, self.initial_rate_spread, 3)
        return np.concatenate([att, rate])

    def sample_inertia_scale(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's per-axis factor on the plant's inertia, shape (3,) (no draw for a fixed factor)."""
        return draw_scale(rng, self.inertia_scale, 3)


PAPER_REFERENCE = Sinusoid(amplitude=(0.2, 0.0, 0.0), frequency=(np.pi / 3, np.pi / 3, np.pi / 3))
PAPER_DISTURBANCE = SinusoidalDisturbance(
    amplitude=(0.5, 0.3, 0.4), frequency=(1.0, 0.5, 0.8), phase=(0.0, np.pi / 2, 0.0)
)

SCENARIOS: dict[str, AttitudeScenario] = {
    s.name: s
    for s in (
        AttitudeScenario(
            name="paper",
            description="paper 000: 0.2 sin(pi t/3) rad roll, the three sinusoidal torque disturbances",
            reference=PAPER_REFERENCE,
            disturbance=PAPER_DISTURBANCE,
        ),
        AttitudeScenario(
            name="paper-step",
            description="paper 000 platform test (our reading): 0.2 rad roll step at t = 1 s, disturbances on",
            reference=SmoothStep(amplitude=(0.2, 0.0, 0.0), t_start=1.0, rise_time=0.3),
            disturbance=PAPER_DISTURBANCE,
            initial_attitude=(0.0, 0.0, 0.0),
        ),
        AttitudeScenario(
            name="nominal",
            description="paper reference and initial state, no disturbance",
            reference=PAPER_REFERENCE,
            disturbance=None,
        ),
        AttitudeScenario(
            name="randomized",
            description="ours: random initial state, disturbance amplitude/frequency/phase, plant inertia x U(0.8, 1.2)",
            reference=PAPER_REFERENCE,
            disturbance=replace(
                PAPER_DISTURBANCE,
                amplitude_scale=(0.5, 1.3),
                frequency_scale=(0.5, 1.5),
                random_phase=True,
            ),
            initial_attitude_spread=0.15,
            initial_rate_spread=0.3,
            inertia_scale=(0.8, 1.2),
        ),
    )
}


# The held-out perturbations of this plant (:func:`uavgym.perturbations.perturb` calls these; module docstring).


def mass_changes(scenario: AttitudeScenario, factor: float) -> dict[str, Any]:
    """``mass+30`` / ``mass-30``: the simulated inertia x ``factor``."""
    return dict(inertia_scale=pert.scaled_range(scenario.inertia_scale, factor))


def step_heights(scenario: AttitudeScenario) -> np.ndarray:
    """``step-disturbance``: :data:`~uavgym.perturbations.STEP_SIZE` x the paper's disturbance amplitude (N m)."""
    return pert.STEP_SIZE * np.asarray(PAPER_DISTURBANCE.amplitude)


def fast_changes(scenario: AttitudeScenario) -> dict[str, Any] | None:
    """``fast-disturbance``: the sinusoidal disturbance faster and larger (None without one)."""
    if scenario.disturbance is None:
        return None
    return dict(disturbance=pert.faster_sinusoid(scenario.disturbance))


def sensor_noise(scenario: AttitudeScenario) -> tuple[float, ...]:
    """``sensor-noise``: :data:`SENSOR_NOISE`."""
    return SENSOR_NOISE


def get_scenario(name: str | AttitudeScenario) -> AttitudeScenario:
    """The named scenario (or a scenario object passed through); a KeyError lists the names."""
    if isinstance(name, AttitudeScenario):
        return name
    return lookup(SCENARIOS, name, "QuadrotorAttitude")
