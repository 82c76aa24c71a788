"""Reference trajectories with their time derivatives, evaluated batch-first.

``reference(t)`` takes times of shape (N,) and returns an array of shape (N, 3, m): the value, the first
and the second derivative of the m reference channels. Controllers that need the derivatives (backstepping
feed-forward) read them from there instead of differentiating numerically.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgym.validation import require_positive


@dataclass(frozen=True)
class Sinusoid:
    """r_i(t) = offset_i + A_i sin(w_i t + phi_i).

    Paper 000: Theta_d = [0.2 sin(pi t / 3), 0, 0] rad, i.e. A = [0.2, 0, 0], w = pi/3 rad/s.
    """

    amplitude: tuple[float, ...]
    frequency: tuple[float, ...]
    phase: tuple[float, ...] | None = None
    offset: tuple[float, ...] | None = None

    def __call__(self, t: np.ndarray) -> np.ndarray:
        a = np.asarray(self.amplitude, dtype=float)
        w = np.asarray(self.frequency, dtype=float)
        ph = np.zeros_like(a) if self.phase is None else np.asarray(self.phase, dtype=float)
        c = np.zeros_like(a) if self.offset is None else np.asarray(self.offset, dtype=float)
        arg = w * t[:, None] + ph
        s, co = np.sin(arg), np.cos(arg)
        return np.stack([c + a * s, a * w * co, -a * w * w * s], axis=1)

    def scale(self) -> np.ndarray:
        """Size of the commanded motion per channel (the amplitude), used to normalise overshoot."""
        return np.abs(np.asarray(self.amplitude, dtype=float))


@dataclass(frozen=True)
class SmoothStep:
    """A step of height A_i at ``t_start`` (s) that rises along a quintic over ``rise_time`` (s).

    r(t) = A s(tau), s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = clip((t - t_start) / rise_time, 0, 1):
    the minimum-jerk profile (Flash & Hogan, J. Neurosci. 5(7), 1985), so the first and second derivatives
    exist and vanish at both ends. The peak rate is 1.875 A / rise_time.
    """

    amplitude: tuple[float, ...]
    t_start: float = 1.0
    rise_time: float = 0.1

    def __post_init__(self) -> None:
        require_positive("rise_time (s)", self.rise_time)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        a = np.asarray(self.amplitude, dtype=float)
        T = self.rise_time
        tau = np.clip((t - self.t_start) / T, 0.0, 1.0)[:, None]
        inside = ((t > self.t_start) & (t < self.t_start + T))[:, None]
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        ds = np.where(inside, (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / T, 0.0)
        dds = np.where(inside, (60 * tau - 180 * tau**2 + 120 * tau**3) / T**2, 0.0)
        return np.stack([a * s, a * ds, a * dds], axis=1)

    def scale(self) -> np.ndarray:
        """Size of the commanded motion per channel (the step height), used to normalise overshoot."""
        return np.abs(np.asarray(self.amplitude, dtype=float))


@dataclass(frozen=True)
class RampSinusoid:
    """r_i(t) = offset_i + slope_i t + A_i sin(w_i t + phi_i), per channel, with per-copy parameters.

    Paper 003: x_d = sin 2t, y_d = cos 2t, z_d = 0.2 t + 5, psi_d = 0 (m, m, m, rad), i.e. A = [1, 1, 0, 0],
    w = [2, 2, 0, 0] rad/s, phi = [0, pi/2, 0, 0], offset = [0, 0, 5, 0], slope = [0, 0, 0.2, 0].

    ``__call__`` evaluates the nominal parameters; :meth:`evaluate` takes one parameter row per copy
    (shape (N, 5, m), rows amplitude, frequency, phase, offset, slope, as :meth:`params` lays them out), so
    a randomised family of trajectories runs through the same code.
    """

    amplitude: tuple[float, ...]
    frequency: tuple[float, ...]
    phase: tuple[float, ...]
    offset: tuple[float, ...]
    slope: tuple[float, ...]

    def __post_init__(self) -> None:
        m = len(self.amplitude)
        if any(len(getattr(self, k)) != m for k in ("frequency", "phase", "offset", "slope")):
            raise ValueError("amplitude, frequency, phase, offset and slope must have one entry per channel")

    @property
    def channels(self) -> int:
        return len(self.amplitude)

    def params(self) -> np.ndarray:
        """The nominal parameters, shape (5, m)."""
        return np.array([self.amplitude, self.frequency, self.phase, self.offset, self.slope], dtype=float)

    @staticmethod
    def evaluate(t: np.ndarray, params: np.ndarray) -> np.ndarray:
        """Value and two derivatives, (N, 3, m), for times (N,) and per-copy parameters (N, 5, m)."""
        a, w, ph, c, v = (params[:, i] for i in range(5))
        arg = w * t[:, None] + ph
        s, co = np.sin(arg), np.cos(arg)
        return np.stack([c + v * t[:, None] + a * s, v + a * w * co, -a * w * w * s], axis=1)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        return self.evaluate(t, np.broadcast_to(self.params(), (t.shape[0], 5, self.channels)))

    def scale(self) -> np.ndarray:
        """Size of the commanded oscillation per channel (the amplitude)."""
        return np.abs(np.asarray(self.amplitude, dtype=float))


@dataclass(frozen=True)
class Steps:
    """r_i(t) = A_i for t >= t_i, else 0: ideal steps (the derivatives are zero; the jump is not a
    derivative a controller can feed forward). Paper 002 tracks steps through its reference model (36).

    :param amplitude: step heights A_i, one per channel
    :param time: step instants t_i (s), one for all channels or one per channel
    """

    amplitude: tuple[float, ...]
    time: float | tuple[float, ...] = 0.0

    def __call__(self, t: np.ndarray) -> np.ndarray:
        a = np.asarray(self.amplitude, dtype=float)
        ts = np.broadcast_to(np.asarray(self.time, dtype=float), a.shape)
        value = np.where(t[:, None] >= ts[None, :] - 1e-12, a, 0.0)
        zero = np.zeros_like(value)
        return np.stack([value, zero, zero], axis=1)

    def scale(self) -> np.ndarray:
        """Size of the commanded motion per channel (the step height)."""
        return np.abs(np.asarray(self.amplitude, dtype=float))


@dataclass(frozen=True)
class SquareWave:
    """r_i(t) = 0 before ``t_start``; then +A_i for the first half of each ``period`` and -A_i for the
    second half (derivatives zero). Paper 002, Fig. 8: "a square reference signal in the yaw axis".

    :param amplitude: A_i per channel (0 for a channel held at zero)
    :param period: full period (s), > 0
    :param t_start: first rising edge (s)
    """

    amplitude: tuple[float, ...]
    period: float = 8.0
    t_start: float = 1.0

    def __post_init__(self) -> None:
        require_positive("period (s)", self.period)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        a = np.asarray(self.amplitude, dtype=float)
        phase = np.mod(t - self.t_start + 1e-12, self.period)
        sign = np.where(phase < 0.5 * self.period, 1.0, -1.0)
        sign = np.where(t >= self.t_start - 1e-12, sign, 0.0)
        value = sign[:, None] * a[None, :]
        zero = np.zeros_like(value)
        return np.stack([value, zero, zero], axis=1)

    def scale(self) -> np.ndarray:
        """Size of the commanded motion per channel (the amplitude)."""
        return np.abs(np.asarray(self.amplitude, dtype=float))


@dataclass(frozen=True)
class ErfReference:
    """r_i(t) = A_i erf(k_i t): a smooth step from 0 to A_i (paper 001: chi1d = [erf(0.5 t), 10 erf(0.4 t),
    15 erf(0.5 t)] deg, i.e. A = (1, 10, 15) deg in rad, k = (0.5, 0.4, 0.5) 1/s), with
    r' = A k (2 / sqrt(pi)) exp(-k^2 t^2) and r'' = -2 k^2 t r'.
    """

    amplitude: tuple[float, ...]
    rate: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.rate) != len(self.amplitude):
            raise ValueError("amplitude and rate must have one entry per channel")
        require_positive("rate (1/s)", self.rate)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        from scipy.special import erf

        a = np.asarray(self.amplitude, dtype=float)
        k = np.asarray(self.rate, dtype=float)
        kt = k * t[:, None]
        d1 = a * k * (2.0 / np.sqrt(np.pi)) * np.exp(-kt**2)
        return np.stack([a * erf(kt), d1, -2.0 * k * kt * d1], axis=1)

    def scale(self) -> np.ndarray:
        """Size of the commanded motion per channel (the final value)."""
        return np.abs(np.asarray(self.amplitude, dtype=float))
