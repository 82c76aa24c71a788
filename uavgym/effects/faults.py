"""Sensor faults as batch-first effects: a frozen spec a scenario holds and its per-copy state, an
:class:`uavgym.effects.protocol.Effect` (a function of time: ``advance()`` does nothing)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavgym.effects.disturbances import PerCopyParams, draw_amplitudes
from uavgym.validation import require_positive, require_scale_range


@dataclass(frozen=True)
class ErfSensorFault:
    """An additive sensor fault that sets in smoothly, s_i(t) = A_i erf(k_i (t - t0)) for t >= t0, else 0.

    Paper 001 (simulation section): s = [0.5 erf(0.3 t), 0.5 erf(0.5 t), 0.5 erf(0.4 t)], "gradual degradation
    due to vibration and thermal shock", added to the measured attitude, y = sat1[chi1 + s]. The paper gives
    no unit; **our reading** is degrees (the paper gives chi1d and chi1(0) in degrees; docs/MODELS.md, paper
    001), so the default amplitudes are 0.5 deg = 8.73e-3 rad.

    :param amplitude: A_i (measured-signal units, rad for paper 001)
    :param rate: k_i (1/s), > 0
    :param start: t0 (s)
    :param amplitude_scale: (lo, hi): each copy's A_i is the nominal times U(lo, hi), per channel
    :param random_sign: draw each channel's sign (+-1) per copy
    """

    amplitude: tuple[float, ...] = tuple(float(v) for v in np.deg2rad([0.5, 0.5, 0.5]))
    rate: tuple[float, ...] = (0.3, 0.5, 0.4)
    start: float = 0.0
    amplitude_scale: tuple[float, float] = (1.0, 1.0)
    random_sign: bool = False

    def __post_init__(self) -> None:
        if len(self.rate) != len(self.amplitude):
            raise ValueError("amplitude and rate must have one entry per channel")
        require_positive("rate (1/s)", self.rate)
        require_scale_range("amplitude_scale", self.amplitude_scale)

    @property
    def channels(self) -> int:
        return len(self.amplitude)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's amplitudes, shape (m,)."""
        return draw_amplitudes(self.amplitude, self.amplitude_scale, rng, self.random_sign)


_erf = np.vectorize(math.erf, otypes=[float])


def erf(x):
    """The error function of x, elementwise (floats or arrays): the C library's erf (:func:`math.erf`), which
    the compiled kernels call for it (:mod:`uavgym.kernels.fixed_wing_attitude` compiles this function as
    :func:`math.erf`); scipy's ``erf`` differs from it in the last bit at many arguments."""
    return _erf(x)


def erf_fault(amplitude, rate, start, t):
    """The erf fault of :class:`ErfSensorFault` at time t (s), elementwise (floats or arrays):
    s = A erf(k max(t - t0, 0)), amplitude A, rate k (1/s), onset t0 (s) (paper 001, simulation section).
    A = 0 is no fault (what a kernel reads for a scenario without one)."""
    return amplitude * erf(rate * np.maximum(t - start, 0.0))


class ErfSensorFaultState(PerCopyParams):
    """Per-copy amplitudes (m,) of an :class:`ErfSensorFault` for N copies, evaluated batch-first (``rate`` (m,)
    and ``spec.start`` are the same for every copy)."""

    def __init__(self, spec: ErfSensorFault, num_envs: int) -> None:
        super().__init__(spec, np.asarray(spec.amplitude, dtype=float), num_envs)
        self.rate = np.asarray(spec.rate, dtype=float)

    def value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """s(t) of shape (N, m) for the copies' times ``t`` (N,) (of copies ``rows`` only, ``t`` their times, if
        given; :class:`uavgym.effects.protocol.Effect`, a function of time)."""
        return erf_fault(self.rows_params(rows), self.rate, self.spec.start, t[:, None])


def fault_kernel_args(fault: ErfSensorFaultState | None, num_envs: int) -> tuple[np.ndarray, np.ndarray, float]:
    """What a compiled kernel reads of an erf fault of 3 channels: the per-copy amplitudes (N, 3), updated in
    place by its resets, the rates (3,) (1/s) and the onset t0 (s); without a fault (``fault`` None), zero
    amplitudes and rates (:func:`erf_fault` is then 0)."""
    if fault is None:
        return np.zeros((num_envs, 3)), np.zeros(3), 0.0
    return fault.params, fault.rate, float(fault.spec.start)
