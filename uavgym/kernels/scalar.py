"""Scalar pieces that the plant kernels and the compiled experts share (one copy, one channel at a time).

:func:`clip` is :func:`uavgym.effects.saturation.saturate` for one entry: ``sat(u) = u_bar sign(u)`` if
``|u| >= u_bar``, else ``u`` (paper 000, Sec. "System Description"); :func:`sign` is ``np.sign``;
:func:`attitude_code` is the termination code of a quadrotor's attitude envelope.
"""

from __future__ import annotations

from uavgym.kernels import libm, njit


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


@njit
def attitude_code(x, angle, rate, max_tilt, max_rate):
    """Termination code of one copy's state ``x``: 1 if an entry is not finite, else 2 if the roll ``x[angle]``
    or the pitch ``x[angle + 1]`` exceeds ``max_tilt`` (rad) in magnitude, else 3 if a body rate
    ``x[rate:rate + 3]`` exceeds ``max_rate`` (rad/s), else 0."""
    for j in range(x.shape[0]):
        if not libm.isfinite(x[j]):
            return 1
    if abs(x[angle]) > max_tilt or abs(x[angle + 1]) > max_tilt:
        return 2
    if abs(x[rate]) > max_rate or abs(x[rate + 1]) > max_rate or abs(x[rate + 2]) > max_rate:
        return 3
    return 0
