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
