"""Scenarios of ``uavgym/FixedWingAttitude-v0`` (paper 001, simulation section; see docs/MODELS.md).

What is the paper's and what is ours:

- ``paper``: chi1d = [erf(0.5 t), 10 erf(0.4 t), 15 erf(0.5 t)] deg, chi1(0) = [2, 0, 0] deg, chi2(0) = 0,
  V(0) = 100 m/s, H = 3000 m (paper); the 1-cosine gust of 5 s with peaks [30, 20, 10] m/s along the body
  (u, v, w) axes (paper; its start t0 = 5 s and the body-axis reading are **ours**, docs/MODELS.md); the
  time-varying d2 (paper, rad/s^2); sensor faults s = 0.5 [erf(0.3 t), erf(0.5 t), erf(0.4 t)] (paper;
  **our reading**: degrees); output saturation u_bar_1 = [8, 12, 18] deg (**ours**: the paper gives no
  value; chosen above the references' final values plus the fault, so that the saturation engages during
  the gust and the transients, not in steady state), input saturation u_bar_2 = 500 N m per axis
  (**ours**, :class:`~uavgym.plants.fixed_wing_attitude.FixedWingParams`). Control period 10 ms, RK4 at 10 ms,
  20 s (**ours**: the paper gives neither).
- ``paper-no-fault``: ``paper`` without the sensor faults.
- ``turbulence-light`` / ``-moderate`` / ``-severe`` (**ours**): ``paper`` with the 1-cosine gust replaced by
  MIL-F-8785C Dryden turbulence of that intensity at 3000 m and 100 m/s
  (:class:`~uavgym.effects.turbulence.DrydenTurbulence`).
- ``randomized`` (**ours**, for learning): moderate turbulence x U(0, 1.5), a 1-cosine gust x U(0, 1) with
  random signs starting at U(2, 12) s, d2 x U(0, 1.5) with random phases, faults x U(0, 2) with random signs,
  initial attitude +- 2 deg around [2, 0, 0] deg.

Held-out perturbations (:func:`perturbed`, :mod:`uavgym.perturbations`): ``mass+30`` / ``mass-30`` scale the
simulated airframe's mass and inertia tensor (J_x, J_y, J_z, J_xz) by 1.3 / 0.7 (aerodynamics and the engine's
maximum thrust kept; the controllers keep the nominal model); ``step-disturbance`` adds a step of half the
paper's d2 peak per channel, (0.2, 0.15, 0.3) rad/s^2, at 40 % of the run; ``fast-disturbance`` makes d2 2.5x
faster and 1.5x larger, the 1-cosine gust 1.5x stronger and 2.5x shorter, and the Dryden turbulence 1.5x
stronger with 2.5x shorter length scales (2.5x its bandwidth V/L); the sensor faults are not disturbances
and stay; ``sensor-noise`` puts :data:`SENSOR_NOISE` on the attitude (before the fault and the output
saturation) and on the gyros.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from uavgym import perturbations as pert
from uavgym.effects.disturbances import SinusoidalDisturbance, StepDisturbance
from uavgym.effects.faults import ErfSensorFault
from uavgym.effects.turbulence import DiscreteGust, DrydenTurbulence
from uavgym.plants.fixed_wing_attitude import FixedWingParams
from uavgym.plants.fixed_wing_attitude_model import FixedWingModel
from uavgym.references import ErfReference
from uavgym.scenarios import check_measurement_noise, lookup
from uavgym.validation import require_nonnegative, require_positive


def _deg(*values: float) -> tuple[float, ...]:
    return tuple(float(v) for v in np.deg2rad(values))


MEASURED_OUTPUTS = ("alpha", "beta", "mu", "p", "q", "r")
"""The measured outputs y, in order."""

SENSOR_NOISE = (pert.ANGLE_NOISE,) * 3 + (pert.RATE_NOISE,) * 3
"""``sensor-noise``: 0.1 deg on the air-data and bank angles, 0.05 deg/s on the gyros (:mod:`uavgym.perturbations`)."""


@dataclass(frozen=True)
class FixedWingScenario:
    """One experiment of paper 001 (data only; the env never branches on the name).

    :param name: registry key
    :param description: one line for docs and tables
    :param plant: the airframe (plant and nominal model alike; :attr:`mass_factor` and :attr:`inertia_factor`
        change the simulated one)
    :param reference: chi1d(t) (rad)
    :param initial_attitude: chi1(0) = [alpha, beta, mu] (rad); chi2(0) = 0, V(0) = the trim airspeed,
        gamma(0) = 0, at the trim altitude
    :param initial_spread: half-widths (rad) of a uniform spread around ``initial_attitude``, or None
    :param gust: the 1-cosine discrete gust, or None
    :param turbulence: Dryden turbulence, or None
    :param d2: sinusoids summed into paper 001's d2 (rad/s^2), one channel per body rate
    :param fault: the additive attitude-sensor fault s, or None
    :param output_limit: u_bar_1 per attitude channel (rad), or None for no output saturation
    :param duration: episode length (s)
    :param control_period: controller sample time (s)
    :param physics_step: RK4 step (s), dividing ``control_period``
    :param steady_state_from: start of the window of the steady-state metrics (s)
    :param convergence_band: |error| band (rad) of the convergence-time metric. Ours: 1 deg, twice the
        fault amplitude (the fault cannot be told from the attitude, so a tighter band measures the fault)
    :param mass_factor: the simulated airframe's mass is ``plant.mass`` times this (its engine's maximum
        thrust kept); the controllers keep ``plant`` (model mismatch)
    :param inertia_factor: the simulated airframe's inertia tensor is ``plant.inertia`` times this
    :param measurement_noise: standard deviation of white Gaussian noise on each measured output
        [alpha, beta, mu (rad), p, q, r (rad/s)], added to the true values (the attitude's before the fault
        and the output saturation), or None for exact sensors
    :param step_disturbance: a step (rad/s^2) added to d2, or None
    """

    name: str
    description: str
    plant: FixedWingParams = FixedWingParams()
    reference: ErfReference = ErfReference(amplitude=_deg(1.0, 10.0, 15.0), rate=(0.5, 0.4, 0.5))
    initial_attitude: tuple[float, float, float] = _deg(2.0, 0.0, 0.0)
    initial_spread: tuple[float, float, float] | None = None
    gust: DiscreteGust | None = None
    turbulence: DrydenTurbulence | None = None
    d2: tuple[SinusoidalDisturbance, ...] = ()
    fault: ErfSensorFault | None = None
    output_limit: tuple[float, float, float] | None = None
    duration: float = 20.0
    control_period: float = 0.01
    physics_step: float = 0.01
    steady_state_from: float = 5.0
    convergence_band: float = float(np.deg2rad(1.0))
    mass_factor: float = 1.0
    inertia_factor: float = 1.0
    measurement_noise: tuple[float, ...] | None = None
    step_disturbance: StepDisturbance | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.plant, FixedWingParams):
            raise TypeError(f"plant must be a FixedWingParams, got {type(self.plant).__name__}")
        require_positive("duration (s)", self.duration)
        require_positive("control_period (s)", self.control_period)
        require_positive("physics_step (s)", self.physics_step)
        require_positive("convergence_band (rad)", self.convergence_band)
        if len(self.initial_attitude) != 3:
            raise ValueError(f"initial_attitude must be (alpha, beta, mu) in rad, got {self.initial_attitude!r}")
        if self.initial_spread is not None:
            if len(self.initial_spread) != 3:
                raise ValueError(f"initial_spread must be 3 values (rad), got {self.initial_spread!r}")
            require_nonnegative("initial_spread (rad)", self.initial_spread)
        if self.output_limit is not None:
            if len(self.output_limit) != 3:
                raise ValueError(f"output_limit must have 3 entries (rad), got {self.output_limit!r}")
            require_positive("output_limit (rad)", self.output_limit)
        if len(self.reference.amplitude) != 3:
            raise ValueError("reference must have 3 channels (alpha, beta, mu)")
        for d in self.d2:
            if d.channels != 3:
                raise ValueError(f"every d2 sinusoid must have 3 channels, got {d.channels}")
        if self.fault is not None and self.fault.channels != 3:
            raise ValueError(f"fault must have 3 channels, got {self.fault.channels}")
        if self.step_disturbance is not None and self.step_disturbance.channels != 3:
            raise ValueError(f"step_disturbance must have 3 channels (rad/s^2), got {self.step_disturbance.channels}")
        require_positive("mass_factor", self.mass_factor)
        require_positive("inertia_factor", self.inertia_factor)
        check_measurement_noise(self.measurement_noise, MEASURED_OUTPUTS)

    @property
    def num_steps(self) -> int:
        """Control steps in one episode."""
        return int(round(self.duration / self.control_period))

    def simulated_params(self) -> FixedWingParams:
        """The airframe as simulated: ``plant`` with mass and inertia times their factors (the maximum thrust
        T_max = thrust_to_weight m g kept, so the thrust-to-weight ratio is divided by ``mass_factor``)."""
        if self.mass_factor == 1.0 and self.inertia_factor == 1.0:
            return self.plant
        p = self.plant
        return replace(p, mass=p.mass * self.mass_factor, inertia=tuple(j * self.inertia_factor for j in p.inertia),
                       thrust_to_weight=p.thrust_to_weight / self.mass_factor)

    def model(self) -> FixedWingModel:
        """What the controllers are told: the nominal model at trim and the output limits."""
        return FixedWingModel.nominal(self.plant, self.output_limit)

    def sample_initial_attitude(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's chi1(0), shape (3,)."""
        x0 = np.asarray(self.initial_attitude, dtype=float)
        if self.initial_spread is not None and max(self.initial_spread) > 0:
            s = np.asarray(self.initial_spread, dtype=float)
            x0 = x0 + rng.uniform(-s, s)
        return x0


PAPER_D2 = (
    SinusoidalDisturbance(amplitude=(0.2, 0.1, 0.3), frequency=(0.1, 0.2, 0.3), phase=(0.0, 0.0, 0.0)),
    SinusoidalDisturbance(amplitude=(0.2, 0.2, 0.3), frequency=(0.4, 0.5, 0.5), phase=(-np.pi / 2,) * 3),
)
"""d2 = [0.2 sin 0.1t - 0.2 cos 0.4t, 0.1 sin 0.2t - 0.2 cos 0.5t, 0.3 sin 0.3t - 0.3 cos 0.5t] rad/s^2
(paper 001), as two sinusoids per channel (-cos wt = sin(wt - pi/2))."""

PAPER_GUST = DiscreteGust(amplitude=(30.0, 20.0, 10.0), duration=5.0, start=5.0)
PAPER_FAULT = ErfSensorFault()
PAPER_OUTPUT_LIMIT = _deg(8.0, 12.0, 18.0)

PAPER = FixedWingScenario(
    name="paper",
    description="paper 001: erf commands [1, 10, 15] deg, 1-cosine gust [30, 20, 10] m/s at 5 s, d2, erf faults, I/O saturation",
    gust=PAPER_GUST,
    d2=PAPER_D2,
    fault=PAPER_FAULT,
    output_limit=PAPER_OUTPUT_LIMIT,
)


def _turbulence(intensity: str) -> FixedWingScenario:
    return replace(PAPER, name=f"turbulence-{intensity}", gust=None,
                   turbulence=DrydenTurbulence(intensity=intensity, altitude=3000.0, airspeed=100.0),
                   description=f"ours: paper with {intensity} Dryden turbulence (MIL-F-8785C) instead of the gust")


SCENARIOS: dict[str, FixedWingScenario] = {
    s.name: s
    for s in (
        PAPER,
        replace(PAPER, name="paper-no-fault", fault=None, description="paper 001 without the sensor faults"),
        _turbulence("light"),
        _turbulence("moderate"),
        _turbulence("severe"),
        replace(
            PAPER,
            name="randomized",
            description="ours: random gust, moderate turbulence x U(0, 1.5), d2 x U(0, 1.5), faults x U(0, 2), start +-2 deg",
            gust=replace(PAPER_GUST, amplitude_scale=(0.0, 1.0), random_sign=True, start_range=(2.0, 12.0)),
            turbulence=DrydenTurbulence(intensity="moderate", sigma_scale=(0.0, 1.5)),
            d2=tuple(replace(d, amplitude_scale=(0.0, 1.5), random_phase=True) for d in PAPER_D2),
            fault=replace(PAPER_FAULT, amplitude_scale=(0.0, 2.0), random_sign=True),
            initial_spread=_deg(2.0, 2.0, 2.0),
        ),
    )
}


# The held-out perturbations of this plant (:func:`uavgym.perturbations.perturb` calls these; module docstring).


def mass_changes(scenario: FixedWingScenario, factor: float) -> dict[str, Any]:
    """``mass+30`` / ``mass-30``: the simulated airframe's mass and inertia x ``factor``."""
    return dict(mass_factor=scenario.mass_factor * factor, inertia_factor=scenario.inertia_factor * factor)


def step_heights(scenario: FixedWingScenario) -> np.ndarray:
    """``step-disturbance``: :data:`~uavgym.perturbations.STEP_SIZE` x the paper's d2 peak per channel (rad/s^2)."""
    return pert.STEP_SIZE * np.sum([d.amplitude for d in PAPER_D2], axis=0)


def fast_changes(scenario: FixedWingScenario) -> dict[str, Any] | None:
    """``fast-disturbance``: d2's sinusoids, the 1-cosine gust and the Dryden turbulence faster and larger
    (None without any of them)."""
    gust, turbulence = scenario.gust, scenario.turbulence
    if not scenario.d2 and gust is None and turbulence is None:
        return None
    if gust is not None:
        gust = replace(gust, amplitude=tuple(pert.FAST_AMPLITUDE * a for a in gust.amplitude),
                       duration=gust.duration / pert.FAST_FREQUENCY)
    if turbulence is not None:
        sigma, length = turbulence.scales()
        turbulence = replace(turbulence, sigma=tuple(float(v) for v in pert.FAST_AMPLITUDE * sigma),
                             scale=tuple(float(v) for v in length / pert.FAST_FREQUENCY))
    return dict(d2=tuple(pert.faster_sinusoid(d) for d in scenario.d2), gust=gust, turbulence=turbulence)


def sensor_noise(scenario: FixedWingScenario) -> tuple[float, ...]:
    """``sensor-noise``: :data:`SENSOR_NOISE`."""
    return SENSOR_NOISE


def get_scenario(name: str | FixedWingScenario) -> FixedWingScenario:
    """The named scenario (or a scenario object passed through); a KeyError lists the names."""
    if isinstance(name, FixedWingScenario):
        return name
    return lookup(SCENARIOS, name, "FixedWingAttitude")
