"""Scenarios of ``uavgym/QuadrotorDelay-v0`` (paper 002, Sec. IV-B and IV-D).

What is the paper's and what is ours:

- ``siso``: one axis as the double integrator (35) with b = 1/I_x of the OS4 vehicle (**ours**), the
  discrete controller at Ts = 10 ms (paper), reference model (36) with omega_c = 5 rad/s (**ours**: the SISO
  figures do not print omega_c, so we take the MIMO value; docs/MODELS.md, paper 002), T_f = 0.1 s and
  h = 100 ms (paper, Fig. 4), all of the delay at the input (35). A 0.2 rad reference step at t = 0.5 s
  and an input load step of -2 rad/s^2 at t = 5 s (**ours**: the paper shows a step and "input load
  disturbances" without numbers). 10 s.
- ``paper-hover``: the nonlinear MIMO hover of Fig. 8: (32)-(33) on the OS4 vehicle (**ours**), h = 150 ms at
  the input, T_f = 0.1 s, omega_c = 5 rad/s (paper), zero roll/pitch reference, a square yaw reference
  (+-0.15 rad, 8 s period, first edge at 1 s: **ours**, the amplitude and period are not printed), height
  held, and wind gusts as low-pass filtered white noise (:class:`~uavgym.effects.disturbances.FilteredWhiteNoise`,
  tau = 0.2 s and a standard deviation of 1 rad/s^2 in roll/pitch, 0.5 rad/s^2 in yaw and 0.5 m/s^2 in
  height, converted to N m / N: **ours**). 20 s.
- ``flight``: Table I's per-axis tuning (b, omega_c, T_f, h) at the flight controller's Ts = 2.5 ms (paper).
  **Our reading** of Table I's b (deg/s^2 per unit input) as the angular acceleration per N m, so the plant's
  inertias are I = 1/b: I_x = I_y = 1/(1500 deg/s^2) = 0.0382, I_z = 1/(1000 deg/s^2) = 0.0573 kg m^2. The
  z row's b (3000) has no unit we can recover; we use b_z = 1/m with m = 1.6 kg (**ours**: the prototype's
  1.3 kg without battery plus a 0.3 kg battery), l = 0.205 m (half the 41 cm rotor distance), OS4's rotor
  coefficients. h = 25 ms at the input of roll, pitch and yaw; the height's 250 ms is the ultrasonic
  sensor's, so it is a measurement delay (paper, Sec. IV-D). Yaw step 0.3 rad at 2 s and height step 0.5 m
  at 6 s during hover (the paper's first flight experiment; the step sizes are ours), the paper-hover gusts.
  12 s.
- ``randomized`` (**ours**, for learning): ``paper-hover`` with the plant's delays x U(0.8, 1.2) (rounded to
  whole periods; the controller is told 150 ms), gust intensity x U(0, 1.5), each plant gain b x U(0.8, 1.25)
  (inertias and mass / that factor; the controller keeps the nominal model), initial attitude +- 0.1 rad and
  rates +- 0.2 rad/s.

Held-out perturbations (:func:`perturbed`, :mod:`uavgym.perturbations`): ``mass+30`` / ``mass-30`` divide every
plant gain b by 1.3 / 0.7 (inertias and mass x 1.3 / 0.7; for ``siso`` the axis' inertia); ``step-disturbance``
adds an input load step of :data:`STEP_ACCELERATION` (twice the gusts' standard deviation, the size of
``siso``'s own load step) in the plant's input units at 40 % of the run; ``fast-disturbance`` makes the gusts
2.5x faster (filter time constant / 2.5) and 1.5x stronger and the load steps 1.5x larger; ``sensor-noise``
puts :func:`sensor_noise` on the (delayed) measured state.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from uavgym import perturbations as pert
from uavgym.effects.delay import TimeDelay
from uavgym.effects.disturbances import FilteredWhiteNoise, StepDisturbance
from uavgym.plants.quadrotor_delay import DoubleIntegratorParams, QuadrotorParams
from uavgym.references import SquareWave, Steps
from uavgym.scenarios import check_measurement_noise, draw_scale, lookup
from uavgym.validation import require_nonnegative, require_positive, require_scale_range

Plant = DoubleIntegratorParams | QuadrotorParams


@dataclass(frozen=True)
class DelayModel:
    """What a controller of ``QuadrotorDelay`` is told (``ControlSpec.model``): the nominal plant, the delays
    it designs for (h_model, which differ from the plant's under the delay-mismatch option) and the paper's
    tuning of the experiment. Everything per input channel.

    :param params: the nominal plant parameters
    :param gain: nominal b per channel (the input gain of each axis' double integrator (35))
    :param input_delay: told h1 per channel (s)
    :param output_delay: told h2 per channel (s)
    :param omega_c: reference-model bandwidth per channel (rad/s), (36)
    :param filter_time: UDE filter time constant T_f per channel (s)
    :param position_index: index in the measurement of each channel's position (angle or height)
    :param rate_index: index in the measurement of each channel's rate
    :param thrust_channel: the channel whose input is the thrust of (33) (tilt-compensated, trimmed by m g),
        or None
    :param trim: the input that holds the nominal plant at rest, per channel
    """

    params: Plant
    gain: tuple[float, ...]
    input_delay: tuple[float, ...]
    output_delay: tuple[float, ...]
    omega_c: tuple[float, ...]
    filter_time: tuple[float, ...]
    position_index: tuple[int, ...]
    rate_index: tuple[int, ...]
    thrust_channel: int | None
    trim: tuple[float, ...]

    @property
    def channels(self) -> int:
        return len(self.gain)


@dataclass(frozen=True)
class DelayScenario:
    """One experiment of paper 002 (data only; the env never branches on the name).

    :param name: registry key
    :param description: one line for docs and tables
    :param plant: the plant's nominal parameters (:class:`DoubleIntegratorParams` or :class:`QuadrotorParams`)
    :param reference: r(t) per input channel (angles in rad, height in m)
    :param delay: the plant's delays and the told delays (:class:`~uavgym.effects.delay.TimeDelay`)
    :param omega_c: reference-model bandwidth per channel (rad/s), for the controllers
    :param filter_time: UDE filter T_f per channel (s), for the controllers
    :param gust: wind gusts (input units), or None
    :param load: input load steps (input units), or None
    :param duration: episode length (s)
    :param control_period: Ts (s)
    :param physics_step: RK4 step (s), dividing ``control_period``
    :param initial_state: x(0) (the plant was at rest there before t = 0); None = zeros
    :param initial_spread: half-widths of a uniform spread around ``initial_state``, per state entry
    :param gain_scale: (lo, hi): each copy's plant gain b per channel is the nominal times U(lo, hi)
    :param steady_state_from: start of the window of steady-state metrics (s)
    :param measurement_noise: standard deviation of white Gaussian noise on each measured output (the plant's
        ``state_names``; rad, rad/s, m, m/s), added to the delayed state, or None for exact measurements
    :param step_disturbance: a further input load step (input units) added to ``load``, or None
    """

    name: str
    description: str
    plant: Plant
    reference: Steps | SquareWave
    delay: TimeDelay
    omega_c: tuple[float, ...]
    filter_time: tuple[float, ...]
    gust: FilteredWhiteNoise | None = None
    load: StepDisturbance | None = None
    duration: float = 10.0
    control_period: float = 0.01
    physics_step: float = 0.01
    initial_state: tuple[float, ...] | None = None
    initial_spread: tuple[float, ...] | None = None
    gain_scale: tuple[float, float] = (1.0, 1.0)
    steady_state_from: float = 2.0
    measurement_noise: tuple[float, ...] | None = None
    step_disturbance: StepDisturbance | None = None

    def __post_init__(self) -> None:
        require_positive("duration (s)", self.duration)
        require_positive("control_period (s)", self.control_period)
        require_positive("physics_step (s)", self.physics_step)
        m, n = self.channels, len(self.plant.state_names)
        for name in ("omega_c", "filter_time"):
            value = getattr(self, name)
            if len(value) != m:
                raise ValueError(f"{name} must have one entry per input channel ({m}), got {value!r}")
            require_positive(name, value)
        for name in ("initial_state", "initial_spread"):
            value = getattr(self, name)
            if value is not None and len(value) != n:
                raise ValueError(f"{name} must have {n} entries ({', '.join(self.plant.state_names)}), got {value!r}")
        if self.initial_spread is not None:
            require_nonnegative("initial_spread", self.initial_spread)
        require_scale_range("gain_scale", self.gain_scale, strict=True)
        check_measurement_noise(self.measurement_noise, self.plant.state_names)
        for name, effect in (("gust", self.gust), ("load", self.load), ("step_disturbance", self.step_disturbance)):
            if effect is not None and effect.channels != m:
                raise ValueError(f"{name} must have {m} channels, got {effect.channels}")
        # delays must be representable at the control period: fail here, with the value, not mid-episode
        self.delay.steps(self.control_period, m)
        self.delay.told_steps(self.control_period, m)

    @property
    def channels(self) -> int:
        """Input channels m (1 for the double integrator, 4 for the quadrotor)."""
        return len(self.plant.input_names)

    @property
    def num_steps(self) -> int:
        """Control steps in one episode."""
        return int(round(self.duration / self.control_period))

    def model(self) -> DelayModel:
        """What the controllers are told (:class:`DelayModel`)."""
        m = self.channels
        h1, h2 = self.delay.told_delays(m)
        p = self.plant
        return DelayModel(
            params=p,
            gain=tuple(float(v) for v in p.gains),
            input_delay=tuple(float(v) for v in h1),
            output_delay=tuple(float(v) for v in h2),
            omega_c=tuple(float(v) for v in self.omega_c),
            filter_time=tuple(float(v) for v in self.filter_time),
            position_index=tuple(p.position_index),
            rate_index=tuple(p.rate_index),
            thrust_channel=p.thrust_channel,
            trim=tuple(float(v) for v in p.trim),
        )

    def sample_initial_state(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's x(0), shape (n,)."""
        n = len(self.plant.state_names)
        x0 = np.zeros(n) if self.initial_state is None else np.asarray(self.initial_state, dtype=float)
        if self.initial_spread is not None and np.any(np.asarray(self.initial_spread) > 0):
            s = np.asarray(self.initial_spread, dtype=float)
            x0 = x0 + rng.uniform(-s, s)
        return x0

    def sample_gain_scale(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's factor on each channel's plant gain, shape (m,) (no draw for a fixed factor)."""
        return draw_scale(rng, self.gain_scale, self.channels)


OS4 = QuadrotorParams()
"""The paper-hover vehicle (our choice: the OS4 quadrotor, see :mod:`uavgym.plants.quadrotor_delay`)."""

FLIGHT_VEHICLE = QuadrotorParams(
    inertia=(1.0 / np.deg2rad(1500.0), 1.0 / np.deg2rad(1500.0), 1.0 / np.deg2rad(1000.0)),
    mass=1.6,
    arm=0.205,
)
"""Our stand-in for the paper's flight prototype (Table I's b read as deg/s^2 per N m; see the module docstring)."""

GUST_ACCELERATION = (1.0, 1.0, 0.5, 0.5)
"""Stationary gust standard deviation per axis as an acceleration (rad/s^2, rad/s^2, rad/s^2, m/s^2): ours."""


def gusts_for(vehicle: QuadrotorParams, t_on: float = 0.0, t_off: float | None = None,
              sigma_scale: tuple[float, float] = (1.0, 1.0)) -> FilteredWhiteNoise:
    """The gusts of :data:`GUST_ACCELERATION` in the vehicle's input units (N m, N)."""
    units = np.concatenate([vehicle.I, [vehicle.mass]])
    return FilteredWhiteNoise(
        sigma=tuple(float(v) for v in np.asarray(GUST_ACCELERATION) * units),
        time_constant=0.2, t_on=t_on, t_off=t_off, sigma_scale=sigma_scale,
    )


SISO_PLANT = DoubleIntegratorParams()
SISO_REFERENCE = Steps(amplitude=(0.2,), time=0.5)
SISO_LOAD = StepDisturbance(amplitude=(-2.0,), time=5.0)
SISO_GUST = FilteredWhiteNoise(sigma=(1.0,), time_constant=0.2)
"""SISO wind of Fig. 6 (ours; docs/MODELS.md, paper 002), in the acceleration units of (35); the experiment
sets the 2-5 s window."""

HOVER_REFERENCE = SquareWave(amplitude=(0.0, 0.0, 0.15, 0.0), period=8.0, t_start=1.0)

SCENARIOS: dict[str, DelayScenario] = {
    s.name: s
    for s in (
        DelayScenario(
            name="siso",
            description="paper 002 (35): one axis, h = 100 ms, T_f = 0.1 s, 0.2 rad step at 0.5 s, load step at 5 s",
            plant=SISO_PLANT,
            reference=SISO_REFERENCE,
            delay=TimeDelay(input=0.1),
            omega_c=(5.0,),
            filter_time=(0.1,),
            load=SISO_LOAD,
            duration=10.0,
        ),
        DelayScenario(
            name="paper-hover",
            description="paper 002 Fig. 8: MIMO hover, h = 150 ms, T_f = 0.1 s, omega_c = 5, square yaw, wind gusts",
            plant=OS4,
            reference=HOVER_REFERENCE,
            delay=TimeDelay(input=0.15),
            omega_c=(5.0, 5.0, 5.0, 5.0),
            filter_time=(0.1, 0.1, 0.1, 0.1),
            gust=gusts_for(OS4),
            duration=20.0,
            physics_step=0.005,
        ),
        DelayScenario(
            name="flight",
            description="paper 002 Table I tuning at Ts = 2.5 ms: yaw and height steps in gusty hover",
            plant=FLIGHT_VEHICLE,
            reference=Steps(amplitude=(0.0, 0.0, 0.3, 0.5), time=(0.0, 0.0, 2.0, 6.0)),
            delay=TimeDelay(input=(0.025, 0.025, 0.025, 0.0), output=(0.0, 0.0, 0.0, 0.25)),
            omega_c=(2.5, 2.5, 4.0, 2.5),
            filter_time=(0.6, 0.6, 1.0, 0.6),
            gust=gusts_for(FLIGHT_VEHICLE),
            duration=12.0,
            control_period=0.0025,
            physics_step=0.0025,
        ),
        DelayScenario(
            name="randomized",
            description="ours: paper-hover with delay x U(0.8, 1.2), gusts x U(0, 1.5), b x U(0.8, 1.25), random start",
            plant=OS4,
            reference=HOVER_REFERENCE,
            delay=TimeDelay(input=0.15, model_input=0.15, scale=(0.8, 1.2)),
            omega_c=(5.0, 5.0, 5.0, 5.0),
            filter_time=(0.1, 0.1, 0.1, 0.1),
            gust=gusts_for(OS4, sigma_scale=(0.0, 1.5)),
            duration=20.0,
            physics_step=0.005,
            initial_spread=(0.1, 0.1, 0.1, 0.2, 0.2, 0.2, 0.0, 0.0),
            gain_scale=(0.8, 1.25),
        ),
    )
}

STEP_ACCELERATION = tuple(2.0 * a for a in GUST_ACCELERATION)
"""``step-disturbance`` per channel as an acceleration (rad/s^2 in roll, pitch, yaw; m/s^2 in height): twice
the gusts' standard deviation :data:`GUST_ACCELERATION` (ours; ``siso``'s load step is 2 rad/s^2 too)."""


def input_units(plant: Plant) -> np.ndarray:
    """Input units per unit of acceleration of each channel: (I_x, I_y, I_z, m) of a quadrotor (N m per
    rad/s^2, N per m/s^2), 1 for the double integrator (35), whose disturbance is an acceleration."""
    if isinstance(plant, QuadrotorParams):
        return np.concatenate([plant.I, [plant.mass]])
    return np.ones(len(plant.input_names))


# The held-out perturbations of this plant (:func:`uavgym.perturbations.perturb` calls these; module docstring).


def mass_changes(scenario: DelayScenario, factor: float) -> dict[str, Any]:
    """``mass+30`` / ``mass-30``: the plant's mass and inertia x ``factor``, as input gains / ``factor``."""
    return dict(gain_scale=pert.scaled_range(scenario.gain_scale, 1.0 / factor))


def step_heights(scenario: DelayScenario) -> np.ndarray:
    """``step-disturbance``: :data:`STEP_ACCELERATION` per channel in the plant's input units."""
    return np.asarray(STEP_ACCELERATION[: scenario.channels]) * input_units(scenario.plant)


def fast_changes(scenario: DelayScenario) -> dict[str, Any] | None:
    """``fast-disturbance``: the filtered-noise gust and the sinusoidal load faster and larger (None without
    either)."""
    gust, load = scenario.gust, scenario.load
    if gust is None and load is None:
        return None
    if gust is not None:
        gust = replace(gust, sigma=tuple(pert.FAST_AMPLITUDE * v for v in gust.sigma),
                       time_constant=gust.time_constant / pert.FAST_FREQUENCY)
    if load is not None:
        load = replace(load, amplitude=tuple(pert.FAST_AMPLITUDE * v for v in load.amplitude))
    return dict(gust=gust, load=load)


def sensor_noise(scenario: DelayScenario) -> tuple[float, ...]:
    """``sensor-noise`` per measured output: 0.1 deg on angles, 0.05 deg/s on rates, and for the quadrotor's
    height (ultrasonic or GNSS) 0.01 m and 0.05 m/s (:mod:`uavgym.perturbations`)."""
    if isinstance(scenario.plant, QuadrotorParams):
        return (pert.ANGLE_NOISE,) * 3 + (pert.RATE_NOISE,) * 3 + (pert.POSITION_NOISE, pert.VELOCITY_NOISE)
    return (pert.ANGLE_NOISE, pert.RATE_NOISE)


def get_scenario(name: str | DelayScenario) -> DelayScenario:
    """The named scenario (or a scenario object passed through); a KeyError lists the names."""
    if isinstance(name, DelayScenario):
        return name
    return lookup(SCENARIOS, name, "QuadrotorDelay")
