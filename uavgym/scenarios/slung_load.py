"""Scenarios of ``uavgym/SlungLoad-v0`` (paper 004, Sec. 4).

What is the paper's and what is ours (the numbers of the paper's simulation section were lost with its
equations, except the controller constants; docs/MODELS.md, paper 004):

- ``paper`` (default): set-point transport. The paper gives an initial swing, an initial position, a
  desired position and a smooth bounded disturbance, but not their values; **ours** (docs/MODELS.md,
  paper 004): quadrotor at rest at the origin, load at rest with alpha(0) = 0.2 rad, beta(0) = -0.15 rad,
  desired position p_Qd = [1, 1, 1] m (a set point from t = 0), and the force disturbance on the quadrotor
  d = [0.5 sin(0.5 t), 0.5 cos(0.5 t), 0.3 sin(0.8 t)] N (smooth, bounded, with a bounded derivative, as
  Assumption 3 asks). 20 s, control period 10 ms, one RK4 step per period (ours: the swing period is
  1.8-2.0 s; with U1 = 0 the total energy drifts by 7e-12 J over 1.5 s at this step,
  ``tests/test_slung_load.py``). The plant: :class:`~uavgym.plants.slung_load.SlungLoadParams`
  (our choice).
- ``nominal`` (ours): ``paper`` without the disturbance.
- ``track`` (ours): trajectory tracking, a horizontal circle of radius 1 m at 0.5 rad/s
  (x_d = sin(0.5 t), y_d = 1 - cos(0.5 t), z_d = 0; peak speed 0.5 m/s) from the ``paper`` start, with the
  ``paper`` disturbance. 30 s.
- ``randomized`` (ours, for learning and robustness): ``paper`` with the payload mass x U(0.5, 1.5), the
  cable length x U(0.7, 1.3) (the controllers keep the nominal 0.2 kg and 1 m: model mismatch), the
  disturbance amplitudes x U(0, 2) with random phases, and the initial swing alpha(0), beta(0) drawn from
  U(-0.3, 0.3) rad (the ``paper`` values are replaced, not perturbed).

Held-out perturbations (:func:`perturbed`, :mod:`uavgym.perturbations`): ``mass+30`` / ``mass-30`` scale the
quadrotor's mass m_Q and the payload's m_L by 1.3 / 0.7 (the point-mass model has no inertia; the cable length
is kept); ``step-disturbance`` adds a force step of half the paper's amplitudes, (0.25, 0.25, 0.15) N, at 40 %
of the run; ``fast-disturbance`` makes the sinusoids 2.5x faster and 1.5x larger; ``sensor-noise`` puts
:data:`SENSOR_NOISE` on the measured state.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from uavgym import perturbations as pert
from uavgym.effects.disturbances import SinusoidalDisturbance, StepDisturbance
from uavgym.plants.slung_load import STATE_NAMES, SlungLoadParams
from uavgym.references import Sinusoid, Steps
from uavgym.scenarios import check_measurement_noise, draw_scale, lookup
from uavgym.validation import require_nonnegative, require_positive, require_scale_range


@dataclass(frozen=True)
class SlungLoadScenario:
    """One experiment of paper 004 (data only; the env never branches on the name).

    :param name: registry key
    :param description: one line for docs and tables
    :param plant: the nominal plant, which the controllers are told (``ControlSpec.model``)
    :param reference: desired quadrotor position p_Qd(t) with two derivatives (3 channels, m)
    :param disturbance: force disturbance d(t) on the quadrotor (3 channels, N), or None
    :param duration: episode length (s)
    :param control_period: Ts (s)
    :param physics_step: RK4 step (s), dividing ``control_period``
    :param initial_state: x(0), 10 entries (:data:`~uavgym.plants.slung_load.STATE_NAMES`)
    :param initial_spread: half-widths of a uniform draw around ``initial_state``, per entry (None: none)
    :param load_mass_scale: (lo, hi): each copy's payload mass is the nominal times U(lo, hi)
    :param cable_length_scale: (lo, hi): each copy's cable length is the nominal times U(lo, hi)
    :param steady_state_from: start of the window of steady-state metrics (s)
    :param quad_mass_factor: the simulated quadrotor's mass is ``plant.quad_mass`` times this (the controllers
        keep ``plant``: model mismatch)
    :param measurement_noise: standard deviation of white Gaussian noise on each measured output (the 10
        state entries, :data:`~uavgym.plants.slung_load.STATE_NAMES`; m, rad, m/s, rad/s), or None for exact
    :param step_disturbance: a force step (N) added to ``disturbance``, or None
    """

    name: str
    description: str
    reference: Steps | Sinusoid
    plant: SlungLoadParams = SlungLoadParams()
    disturbance: SinusoidalDisturbance | None = None
    duration: float = 20.0
    control_period: float = 0.01
    physics_step: float = 0.01
    initial_state: tuple[float, ...] = (0.0, 0.0, 0.0, 0.2, -0.15, 0.0, 0.0, 0.0, 0.0, 0.0)
    initial_spread: tuple[float, ...] | None = None
    load_mass_scale: tuple[float, float] = (1.0, 1.0)
    cable_length_scale: tuple[float, float] = (1.0, 1.0)
    steady_state_from: float = 10.0
    quad_mass_factor: float = 1.0
    measurement_noise: tuple[float, ...] | None = None
    step_disturbance: StepDisturbance | None = None

    def __post_init__(self) -> None:
        require_positive("duration (s)", self.duration)
        require_positive("control_period (s)", self.control_period)
        require_positive("physics_step (s)", self.physics_step)
        n = len(STATE_NAMES)
        for name in ("initial_state", "initial_spread"):
            value = getattr(self, name)
            if value is not None and len(value) != n:
                raise ValueError(f"{name} must have {n} entries ({', '.join(STATE_NAMES)}), got {value!r}")
        if self.initial_spread is not None:
            require_nonnegative("initial_spread", self.initial_spread)
        if not all(abs(v) < np.pi / 2 for v in self.initial_state[3:5]):
            raise ValueError(
                f"the initial swing angles must lie in (-pi/2, pi/2) (Assumption 2), got {self.initial_state[3:5]!r}"
            )
        for name in ("load_mass_scale", "cable_length_scale"):
            require_scale_range(name, getattr(self, name), strict=True)
        for name, effect in (("disturbance", self.disturbance), ("step_disturbance", self.step_disturbance)):
            if effect is not None and effect.channels != 3:
                raise ValueError(f"{name} must have 3 channels (d_x, d_y, d_z), got {effect.channels}")
        require_positive("quad_mass_factor", self.quad_mass_factor)
        check_measurement_noise(self.measurement_noise, STATE_NAMES)

    @property
    def num_steps(self) -> int:
        """Control steps in one episode."""
        return int(round(self.duration / self.control_period))

    def sample_start(self, rng: np.random.Generator) -> tuple[np.ndarray, float, float]:
        """One copy's x(0), payload mass (kg) and cable length (m), drawn in this order."""
        x0 = np.asarray(self.initial_state, dtype=float)
        if self.initial_spread is not None:
            s = np.asarray(self.initial_spread, dtype=float)
            x0 = x0 + rng.uniform(-s, s)
        mass = self.plant.load_mass * draw_scale(rng, self.load_mass_scale)
        length = self.plant.cable_length * draw_scale(rng, self.cable_length_scale)
        return x0, float(mass), float(length)

    def simulated_plant(self) -> SlungLoadParams:
        """The plant as simulated: ``plant`` with the quadrotor's mass times ``quad_mass_factor``."""
        if self.quad_mass_factor == 1.0:
            return self.plant
        return dataclasses.replace(self.plant, quad_mass=self.plant.quad_mass * self.quad_mass_factor)


PAPER_DISTURBANCE = SinusoidalDisturbance(
    amplitude=(0.5, 0.5, 0.3), frequency=(0.5, 0.5, 0.8), phase=(0.0, np.pi / 2, 0.0)
)
"""d = [0.5 sin(0.5 t), 0.5 cos(0.5 t), 0.3 sin(0.8 t)] N (ours; docs/MODELS.md, paper 004)."""

SET_POINT = Steps(amplitude=(1.0, 1.0, 1.0), time=0.0)
"""p_Qd = [1, 1, 1] m from t = 0 (ours; docs/MODELS.md, paper 004)."""

CIRCLE = Sinusoid(amplitude=(1.0, 1.0, 0.0), frequency=(0.5, 0.5, 0.0), phase=(0.0, -np.pi / 2, 0.0),
                  offset=(0.0, 1.0, 0.0))
"""x_d = sin(0.5 t), y_d = 1 - cos(0.5 t), z_d = 0 (m): radius 1 m, 0.5 rad/s (ours)."""

PAPER = SlungLoadScenario(
    name="paper",
    description="paper 004 Sec. 4: set point [1, 1, 1] m, initial swing (0.2, -0.15) rad, sinusoidal force "
                "disturbance (values ours)",
    reference=SET_POINT,
    disturbance=PAPER_DISTURBANCE,
)

SCENARIOS: dict[str, SlungLoadScenario] = {
    s.name: s
    for s in (
        PAPER,
        dataclasses.replace(PAPER, name="nominal", description="ours: paper without the disturbance", disturbance=None),
        dataclasses.replace(
            PAPER, name="track", description="ours: 1 m circle at 0.5 rad/s with the paper's disturbance",
            reference=CIRCLE, duration=30.0,
        ),
        dataclasses.replace(
            PAPER, name="randomized",
            description="ours: paper with m_L x U(0.5, 1.5), l x U(0.7, 1.3), disturbance x U(0, 2) random phase, "
                        "swing U(-0.3, 0.3) rad",
            disturbance=dataclasses.replace(PAPER_DISTURBANCE, amplitude_scale=(0.0, 2.0), random_phase=True),
            initial_state=(0.0,) * 10,
            initial_spread=(0.0, 0.0, 0.0, 0.3, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0),
            load_mass_scale=(0.5, 1.5),
            cable_length_scale=(0.7, 1.3),
        ),
    )
}


SENSOR_NOISE = ((pert.POSITION_NOISE,) * 3 + (pert.ANGLE_NOISE,) * 2 + (pert.VELOCITY_NOISE,) * 3
                + (pert.RATE_NOISE,) * 2)
"""``sensor-noise``: RTK GNSS position (0.01 m) and velocity (0.05 m/s); the swing angles and rates as from an
IMU on the cable, 0.1 deg and 0.05 deg/s (:mod:`uavgym.perturbations`)."""


# The held-out perturbations of this plant (:func:`uavgym.perturbations.perturb` calls these; module docstring).


def mass_changes(scenario: SlungLoadScenario, factor: float) -> dict[str, Any]:
    """``mass+30`` / ``mass-30``: the simulated quadrotor's and load's masses x ``factor``."""
    return dict(quad_mass_factor=scenario.quad_mass_factor * factor,
                load_mass_scale=pert.scaled_range(scenario.load_mass_scale, factor))


def step_heights(scenario: SlungLoadScenario) -> np.ndarray:
    """``step-disturbance``: :data:`~uavgym.perturbations.STEP_SIZE` x the paper's disturbance amplitude (N)."""
    return pert.STEP_SIZE * np.asarray(PAPER_DISTURBANCE.amplitude)


def fast_changes(scenario: SlungLoadScenario) -> dict[str, Any] | None:
    """``fast-disturbance``: the sinusoidal disturbance faster and larger (None without one)."""
    if scenario.disturbance is None:
        return None
    return dict(disturbance=pert.faster_sinusoid(scenario.disturbance))


def sensor_noise(scenario: SlungLoadScenario) -> tuple[float, ...]:
    """``sensor-noise``: :data:`SENSOR_NOISE`."""
    return SENSOR_NOISE


def get_scenario(name: str | SlungLoadScenario) -> SlungLoadScenario:
    """The named scenario (or a scenario object passed through); a KeyError lists the names."""
    if isinstance(name, SlungLoadScenario):
        return name
    return lookup(SCENARIOS, name, "SlungLoad")
