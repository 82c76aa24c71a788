"""External disturbances as batch-first effects."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """d_i(t) = A_i sin(w_i t + phi_i), one sinusoid per channel, with optional per-copy randomisation.

    Paper 000 uses d = [0.5 sin t, 0.3 cos 0.5t, 0.4 sin 0.8t] N m, i.e. A = [0.5, 0.3, 0.4],
    w = [1, 0.5, 0.8] rad/s, phi = [0, pi/2, 0] rad.

    :param amplitude: nominal amplitudes A (input units, e.g. N m), one per channel
    :param frequency: nominal angular frequencies w (rad/s)
    :param phase: nominal phases phi (rad)
    :param amplitude_scale: (lo, hi): each copy's A_i is the nominal times U(lo, hi)
    :param frequency_scale: (lo, hi): each copy's w_i is the nominal times U(lo, hi)
    :param random_phase: if True, each copy's phi_i is drawn from U(0, 2 pi) instead of the nominal
    """

    amplitude: tuple[float, ...]
    frequency: tuple[float, ...]
    phase: tuple[float, ...]
    amplitude_scale: tuple[float, float] = (1.0, 1.0)
    frequency_scale: tuple[float, float] = (1.0, 1.0)
    random_phase: bool = False

    def __post_init__(self) -> None:
        m = len(self.amplitude)
        if len(self.frequency) != m or len(self.phase) != m:
            raise ValueError("amplitude, frequency and phase must have one entry per channel")
        for name in ("amplitude_scale", "frequency_scale"):
            lo, hi = getattr(self, name)
            if not (0 <= lo <= hi):
                raise ValueError(f"{name} must be (lo, hi) with 0 <= lo <= hi, got {(lo, hi)!r}")

    @property
    def channels(self) -> int:
        return len(self.amplitude)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's parameters, shape (3, m): rows amplitude, frequency, phase."""
        a = np.asarray(self.amplitude, dtype=float)
        w = np.asarray(self.frequency, dtype=float)
        ph = np.asarray(self.phase, dtype=float)
        m = self.channels
        if self.amplitude_scale != (1.0, 1.0):
            a = a * rng.uniform(*self.amplitude_scale, size=m)
        if self.frequency_scale != (1.0, 1.0):
            w = w * rng.uniform(*self.frequency_scale, size=m)
        if self.random_phase:
            ph = rng.uniform(0.0, 2.0 * np.pi, size=m)
        return np.stack([a, w, ph])


class SinusoidalDisturbanceState:
    """Per-copy parameters of a :class:`SinusoidalDisturbance` for N copies, evaluated batch-first."""

    def __init__(self, spec: SinusoidalDisturbance, num_envs: int) -> None:
        self.spec = spec
        self.params = np.zeros((num_envs, 3, spec.channels))

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """Redraw the parameters of the copies ``rows``, copy ``rows[j]`` from ``rngs[j]``."""
        for rng, row in zip(rngs, rows):
            self.params[row] = self.spec.sample(rng)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """d(t) of shape (N, m) for the copies' times ``t`` of shape (N,)."""
        a, w, ph = self.params[:, 0], self.params[:, 1], self.params[:, 2]
        return a * np.sin(w * t[:, None] + ph)


@dataclass(frozen=True)
class PowerSinusoidSum:
    """d_c(t) = g_c [sum_j a_j sin^(p_j)(s_c w_j t + phi_j + delta_c) + b exp(-t / tau)], the same sum on
    every channel c, with optional per-copy gains g_c, frequency factors s_c and phase shifts delta_c.

    Paper 003's lumped disturbance D = 0.5 sin t + 0.5 sin^3 t + 0.5 cos^3 t + 0.001 e^-t, "added to every
    channel": terms a = (0.5, 0.5, 0.5), w = (1, 1, 1) rad/s, phi = (0, 0, pi/2) (cos = sin shifted by pi/2),
    p = (1, 3, 3), b = 0.001, tau = 1 s, and g_c = 1 on each of the channels.

    :param amplitude: a_j of each term (input units per unit gain)
    :param frequency: w_j (rad/s)
    :param phase: phi_j (rad)
    :param power: p_j, positive odd integers (so the sign of the sine survives)
    :param channels: number of channels the sum is applied to
    :param gain: nominal g_c per channel (defaults to 1 on each)
    :param decay_amplitude: b
    :param decay_time: tau (s), > 0
    :param gain_scale: (lo, hi): each copy's g_c is the nominal times U(lo, hi), per channel
    :param frequency_scale: (lo, hi): each copy's s_c is U(lo, hi), per channel
    :param random_phase: if True, each copy's delta_c is U(0, 2 pi) per channel (else 0)
    """

    amplitude: tuple[float, ...]
    frequency: tuple[float, ...]
    phase: tuple[float, ...]
    power: tuple[int, ...]
    channels: int
    gain: tuple[float, ...] | None = None
    decay_amplitude: float = 0.0
    decay_time: float = 1.0
    gain_scale: tuple[float, float] = (1.0, 1.0)
    frequency_scale: tuple[float, float] = (1.0, 1.0)
    random_phase: bool = False

    def __post_init__(self) -> None:
        k = len(self.amplitude)
        if len(self.frequency) != k or len(self.phase) != k or len(self.power) != k:
            raise ValueError("amplitude, frequency, phase and power must have one entry per term")
        if any(int(p) != p or p < 1 or p % 2 == 0 for p in self.power):
            raise ValueError(f"power must hold positive odd integers, got {self.power!r}")
        if not (isinstance(self.channels, int) and self.channels >= 1):
            raise ValueError(f"channels must be a positive integer, got {self.channels!r}")
        if self.gain is not None and len(self.gain) != self.channels:
            raise ValueError(f"gain must have {self.channels} entries, got {self.gain!r}")
        if not self.decay_time > 0:
            raise ValueError(f"decay_time must be > 0, got {self.decay_time!r}")
        for name in ("gain_scale", "frequency_scale"):
            lo, hi = getattr(self, name)
            if not (0 <= lo <= hi):
                raise ValueError(f"{name} must be (lo, hi) with 0 <= lo <= hi, got {(lo, hi)!r}")

    def nominal_gain(self) -> np.ndarray:
        return np.ones(self.channels) if self.gain is None else np.asarray(self.gain, dtype=float)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's parameters, shape (3, channels): rows gain, frequency factor, phase shift."""
        c = self.channels
        g = self.nominal_gain()
        s = np.ones(c)
        d = np.zeros(c)
        if self.gain_scale != (1.0, 1.0):
            g = g * rng.uniform(*self.gain_scale, size=c)
        if self.frequency_scale != (1.0, 1.0):
            s = rng.uniform(*self.frequency_scale, size=c)
        if self.random_phase:
            d = rng.uniform(0.0, 2.0 * np.pi, size=c)
        return np.stack([g, s, d])

    def evaluate(self, t: np.ndarray, params: np.ndarray) -> np.ndarray:
        """d(t) of shape (N, channels) for times (N,) and per-copy parameters (N, 3, channels)."""
        g, s, d = params[:, 0], params[:, 1], params[:, 2]
        total = self.decay_amplitude * np.exp(-t / self.decay_time)[:, None] * np.ones_like(g)
        for a, w, ph, p in zip(self.amplitude, self.frequency, self.phase, self.power):
            total = total + a * np.sin(s * w * t[:, None] + ph + d) ** int(p)
        return g * total


class PowerSinusoidSumState:
    """Per-copy parameters of a :class:`PowerSinusoidSum` for N copies, evaluated batch-first."""

    def __init__(self, spec: PowerSinusoidSum, num_envs: int) -> None:
        self.spec = spec
        self.params = np.zeros((num_envs, 3, spec.channels))
        self.params[:, 0] = spec.nominal_gain()
        self.params[:, 1] = 1.0

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """Redraw the parameters of the copies ``rows``, copy ``rows[j]`` from ``rngs[j]``."""
        for rng, row in zip(rngs, rows):
            self.params[row] = self.spec.sample(rng)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """d(t) of shape (N, channels) for the copies' times ``t`` of shape (N,)."""
        return self.spec.evaluate(t, self.params)
