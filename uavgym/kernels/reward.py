"""Kernel of the bounded tracking reward (:class:`uavgym.rewards.TrackingReward`), copy by copy.

Numpy twin (the specification): :meth:`uavgym.rewards.TrackingReward.numpy_reward`; ``tests/test_rewards.py``
compares the two. At one copy the numpy form costs some twenty small array calls per step, more than the
plant's whole compiled step, so the envs call this. Importing this module imports numba.
"""

from __future__ import annotations

import numpy as np

from uavgym.kernels import libm, njit


@njit
def bounded(q, rational):
    """b(q): q / (1 + q) (``rational``) or 1 - exp(-q)."""
    if rational:
        return 1.0 - 1.0 / (1.0 + q)
    return -libm.expm1(-q)


@njit
def copy_reward(error, scales, i, effort, saturated, code, coarse_factor, rational, w_effort, w_saturation, penalty):
    """The reward of copy ``i`` for its mean squared normalised input ``effort``."""
    if code[i] > 0:
        return -penalty
    k, m = error.shape[1], saturated.shape[1]
    per_axis = scales.shape[0] > 1
    q = 0.0
    for j in range(k):
        e = error[i, j] / (scales[j] if per_axis else scales[0])
        q = q + e * e
    q = q / k
    if not libm.isfinite(q):
        q = np.inf
    cost = 0.5 * (bounded(q, rational) + bounded(q / (coarse_factor * coarse_factor), rational))
    u = effort
    if libm.isnan(u):
        u = 1.0
    u = min(max(u, 0.0), 1.0)
    n_sat = 0
    for j in range(m):
        n_sat += saturated[i, j]
    cost = (cost + w_effort * u) + w_saturation * (n_sat / m)
    return 1.0 - cost / ((1.0 + w_effort) + w_saturation)


@njit
def tracking_reward(error, scales, effort, saturated, code, coarse_factor, rational, w_effort, w_saturation,
                    penalty, out):
    """The reward of one control period per copy, written into ``out`` (N,).

    :param error: tracking errors (N, k); ``scales`` (1,) or (k,)
    :param effort: mean squared normalised applied input (N,), clipped to [0, 1] (NaN counts as 1)
    :param saturated: (N, m) bool; ``code`` (N,) termination codes
    """
    for i in range(error.shape[0]):
        out[i] = copy_reward(error, scales, i, effort[i], saturated, code, coarse_factor, rational, w_effort,
                             w_saturation, penalty)


@njit
def tracking_reward_of_inputs(error, scales, applied, trim, half, saturated, code, coarse_factor, rational, w_effort,
                              w_saturation, penalty, out):
    """:func:`tracking_reward` with the effort of the applied inputs (N, m): E = mean_j (((u_j - trim_j) /
    half_j)^2), summed left to right as numpy sums a short row."""
    m = applied.shape[1]
    for i in range(error.shape[0]):
        total = 0.0
        for j in range(m):
            v = (applied[i, j] - trim[j]) / half[j]
            total = total + v * v
        out[i] = copy_reward(error, scales, i, total / m, saturated, code, coarse_factor, rational, w_effort,
                             w_saturation, penalty)
