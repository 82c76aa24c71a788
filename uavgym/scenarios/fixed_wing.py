"""Scenarios of ``uavgym/FixedWingAttitude-v0`` (paper 001, simulation section; RECOVERED.md 2.3).

What is the paper's and what is ours:

- ``paper``: chi1d = [erf(0.5 t), 10 erf(0.4 t), 15 erf(0.5 t)] deg, chi1(0) = [2, 0, 0] deg, chi2(0) = 0,
  V(0) = 100 m/s, H = 3000 m (paper); the 1-cosine gust of 5 s with peaks [30, 20, 10] m/s along the body
  (u, v, w) axes (paper; its start t0 = 5 s and the body-axis reading are **ours**, RECOVERED.md 2.3); the
  time-varying d2 (paper, rad/s^2); sensor faults s = 0.5 [erf(0.3 t), erf(0.5 t), erf(0.4 t)] (paper;
  **our reading**: degrees); output saturation u_bar_1 = [8, 12, 18] deg (**ours**: the paper gives no
  value; chosen above the references' final values plus the fault, so that the saturation engages during
  the gust and the transients, not in steady state), input saturation u_bar_2 = 500 N m per axis
  (**ours**, :class:`~uavgym.plants.fixed_wing.FixedWingParams`). Control period 10 ms, RK4 at 10 ms,
  20 s (**ours**: the paper gives neither).
- ``paper-no-fault``: ``paper`` without the sensor faults.
- ``turbulence-light`` / ``-moderate`` / ``-severe`` (**ours**): ``paper`` with the 1-cosine gust replaced by
  MIL-F-8785C Dryden turbulence of that intensity at 3000 m and 100 m/s
  (:class:`~uavgym.effects.turbulence.DrydenTurbulence`).
- ``randomized`` (**ours**, for learning): moderate turbulence x U(0, 1.5), a 1-cosine gust x U(0, 1) with
  random signs starting at U(2, 12) s, d2 x U(0, 1.5) with random phases, faults x U(0, 2) with random signs,
  initial attitude +- 2 deg around [2, 0, 0] deg.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from uavgym.effects.disturbances import SinusoidalDisturbance
from uavgym.effects.faults import ErfSensorFault
from uavgym.effects.turbulence import DiscreteGust, DrydenTurbulence
from uavgym.plants.fixed_wing import FixedWingParams
from uavgym.plants.fixed_wing_model import FixedWingModel
from uavgym.references import ErfReference
from uavgym.scenarios import lookup
from uavgym.validation import require_nonnegative, require_positive


def _deg(*values: float) -> tuple[float, ...]:
    return tuple(float(v) for v in np.deg2rad(values))


@dataclass(frozen=True)
class FixedWingScenario:
    """One experiment of paper 001 (data only; the env never branches on the name).

    :param name: registry key
    :param description: one line for docs and tables
    :param params: the airframe (plant and nominal model alike)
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
    """

    name: str
    description: str
    params: FixedWingParams = FixedWingParams()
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

    def __post_init__(self) -> None:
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

    @property
    def num_steps(self) -> int:
        """Control steps in one episode."""
        return int(round(self.duration / self.control_period))

    def model(self) -> FixedWingModel:
        """What the controllers are told: the nominal model at trim and the output limits."""
        return FixedWingModel.nominal(self.params, self.output_limit)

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


def get_scenario(name: str | FixedWingScenario) -> FixedWingScenario:
    """The named scenario (or a scenario object passed through); a KeyError lists the names."""
    if isinstance(name, FixedWingScenario):
        return name
    return lookup(SCENARIOS, name, "FixedWingAttitude")
