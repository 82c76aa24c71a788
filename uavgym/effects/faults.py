"""Sensor faults as batch-first effects: a frozen spec a scenario holds and its per-copy state, an
:class:`uavgym.effects.protocol.Effect` (a function of time: ``advance()`` does nothing)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import erf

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


class ErfSensorFaultState(PerCopyParams):
    """Per-copy amplitudes (m,) of an :class:`ErfSensorFault` for N copies, evaluated batch-first (``rate`` (m,)
    and ``spec.start`` are the same for every copy)."""

    def __init__(self, spec: ErfSensorFault, num_envs: int) -> None:
        super().__init__(spec, np.asarray(spec.amplitude, dtype=float), num_envs)
        self.rate = np.asarray(spec.rate, dtype=float)

    def value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """s(t) of shape (N, m) for the copies' times ``t`` (N,) (of copies ``rows`` only, ``t`` their times, if
        given; :class:`uavgym.effects.protocol.Effect`, a function of time)."""
        tau = np.maximum(t - self.spec.start, 0.0)[:, None]
        return self.rows_params(rows) * erf(self.rate * tau)
