"""Scalar pieces that the plant kernels and the compiled experts share (one copy, one channel at a time).

:func:`clip` is :func:`uavgym.effects.saturation.saturate` for one entry: ``sat(u) = u_bar sign(u)`` if
``|u| >= u_bar``, else ``u`` (paper 000, Sec. "System Description"); :func:`sign` is ``np.sign``.
"""

from __future__ import annotations

from uavgym.kernels import njit


@njit
def clip(v, limit):
    """np.minimum(np.maximum(v, -limit), limit) of one float (a NaN stays NaN)."""
    if v < -limit:
        return -limit
    if v > limit:
        return limit
    return v


@njit
def sign(x):
    """np.sign(x) of a float (0 at 0, NaN at NaN)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    if x == 0.0:
        return 0.0
    return x
