"""Held-out perturbations: named changes of any scenario of any plant, for evaluating a controller on
conditions it was neither designed nor trained for (a learner trains on ``randomized``; it is evaluated on
``randomized`` under these, with held-out seeds, paired against the expert).

=====================  ===================================================================================
name                   what changes (every plant; the sizes per plant are in its scenario module's
                       hooks, :data:`PLANT_HOOKS`, and in docs/PERTURBATIONS.md)
=====================  ===================================================================================
``mass+30``            the simulated plant's mass and inertia x 1.3 (:data:`MASS_FACTORS`); the
                       controllers keep the nominal model (``ControlSpec.model``), so this is plant
                       mismatch they are not told about, as in the ``randomized`` scenarios
``mass-30``            the same x 0.7
``step-disturbance``   a constant force/torque switched on at :data:`STEP_TIME` x the duration on the
                       plant's disturbance channels, on top of the scenario's disturbance
``fast-disturbance``   the scenario's disturbances :data:`FAST_FREQUENCY` x faster and
                       :data:`FAST_AMPLITUDE` x larger
``sensor-noise``       white Gaussian noise on every measured output (the scenario's
                       ``measurement_noise``), with the sensor figures below
=====================  ===================================================================================

A perturbation applies on top of any scenario: :func:`perturb` does what is the same for every plant (check
the name, build the step, name the result) and asks the scenario's own module (``uavgym/scenarios/<plant>.py``)
for what differs, through the functions :data:`PLANT_HOOKS` names: ``mass_changes(scenario, factor)`` (the
fields that scale the simulated mass and inertia), ``step_heights(scenario)`` (the step per disturbance
channel), ``fast_changes(scenario)`` (the disturbance fields made faster, None without a disturbance) and
``sensor_noise(scenario)`` (one standard deviation per measured output). The result is a
``dataclasses.replace`` of the scenario.
"""

from __future__ import annotations

import dataclasses
import importlib
from typing import Any, Sequence

import numpy as np

from uavgym.effects.disturbances import SinusoidalDisturbance, StepDisturbance

PERTURBATIONS: tuple[str, ...] = ("mass+30", "mass-30", "step-disturbance", "fast-disturbance", "sensor-noise")
"""The names :func:`perturb` knows."""

MASS_FACTORS: dict[str, float] = {"mass+30": 1.3, "mass-30": 0.7}
"""Factor on the simulated plant's mass and inertia per mass perturbation."""

STEP_TIME = 0.4
"""The step disturbance switches on at this fraction of the scenario's duration (8 s of a 20 s run)."""
STEP_SIZE = 0.5
"""Height of the step disturbance as a fraction of the paper's disturbance peak per channel (plants whose
paper gives a disturbance amplitude; the delay plant states its own size)."""

FAST_FREQUENCY = 2.5
"""Factor on the disturbances' frequencies (a filtered-noise or gust time scale is divided by it)."""
FAST_AMPLITUDE = 1.5
"""Factor on the disturbances' amplitudes (or standard deviations)."""

ANGLE_NOISE = float(np.deg2rad(0.1))
"""Standard deviation (rad) of a measured angle (attitude, aerodynamic or swing angle): our choice, 0.1 deg,
the short-term noise of an attitude estimate (AHRS units specify 0.5-1 deg absolute accuracy, mostly a
slowly varying error that white noise does not model)."""
RATE_NOISE = float(np.deg2rad(0.05))
"""Standard deviation (rad/s) of a measured angular rate: 0.05 deg/s, the total RMS noise of the
InvenSense MPU-6000 gyroscope at its 100 Hz filter setting (product specification PS-MPU-6000A, rev. 3.4,
Sec. 6.1)."""
POSITION_NOISE = 0.01
"""Standard deviation (m) of a measured position: 0.01 m, the RTK position accuracy of the u-blox ZED-F9P
GNSS receiver (0.01 m + 1 ppm CEP, data sheet)."""
VELOCITY_NOISE = 0.05
"""Standard deviation (m/s) of a measured velocity: 0.05 m/s, the ZED-F9P's velocity accuracy (data sheet)."""


def check_perturbation(name: str) -> str:
    """``name`` if it is a perturbation, else a ValueError that lists the valid names."""
    if not isinstance(name, str) or name not in PERTURBATIONS:
        raise ValueError(f"unknown perturbation {name!r}; valid: {', '.join(PERTURBATIONS)}")
    return name


PLANT_HOOKS = ("mass_changes", "step_heights", "fast_changes", "sensor_noise")
"""The functions a plant's scenario module defines for :func:`perturb` (module docstring)."""


def perturb(scenario: Any, name: str) -> Any:
    """``scenario`` (a scenario object of any plant) under the perturbation ``name``.

    :param scenario: a frozen scenario dataclass of one of the plants
    :param name: one of :data:`PERTURBATIONS`
    :return: the perturbed scenario, named ``"<scenario>/<perturbation>"``
    """
    check_perturbation(name)
    module = importlib.import_module(type(scenario).__module__)
    missing = [hook for hook in PLANT_HOOKS if not hasattr(module, hook)]
    if missing:
        raise TypeError(f"{type(scenario).__name__} has no perturbations (its module defines no {', '.join(missing)})")
    if name in MASS_FACTORS:
        changes = module.mass_changes(scenario, MASS_FACTORS[name])
    elif name == "step-disturbance":
        changes = {"step_disturbance": step_at(scenario.duration, module.step_heights(scenario))}
    elif name == "fast-disturbance":
        changes = module.fast_changes(scenario)
        if changes is None:
            raise ValueError(f"fast-disturbance needs a disturbance, and scenario {scenario.name!r} has none")
    else:  # sensor-noise
        changes = {"measurement_noise": module.sensor_noise(scenario)}
    return renamed(scenario, name, **changes)


# ---------------------------------------------------------------- helpers of the scenario modules


def renamed(scenario: Any, name: str, **changes: Any) -> Any:
    """``dataclasses.replace(scenario, **changes)`` named and described as ``scenario`` under ``name``."""
    return dataclasses.replace(
        scenario, name=f"{scenario.name}/{name}", description=f"{scenario.description}; perturbed: {name}", **changes
    )


def scaled_range(value: tuple[float, float], factor: float) -> tuple[float, float]:
    """A randomisation range (lo, hi) times ``factor``."""
    return (value[0] * factor, value[1] * factor)


def step_at(duration: float, amplitude: Sequence[float]) -> StepDisturbance:
    """The step disturbance of height ``amplitude`` per channel switched on at :data:`STEP_TIME` x ``duration``."""
    return StepDisturbance(amplitude=tuple(float(a) for a in amplitude), time=STEP_TIME * duration)


def faster_sinusoid(spec: SinusoidalDisturbance) -> SinusoidalDisturbance:
    """``spec`` with frequencies x :data:`FAST_FREQUENCY` and amplitudes x :data:`FAST_AMPLITUDE` (its
    randomisation ranges, applied on top, unchanged)."""
    return dataclasses.replace(
        spec,
        amplitude=tuple(FAST_AMPLITUDE * a for a in spec.amplitude),
        frequency=tuple(FAST_FREQUENCY * w for w in spec.frequency),
    )
