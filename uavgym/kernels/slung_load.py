"""The slung-load plant over one control period with the force and the disturbance held, written once
(compiled with numba, or run as Python): what :meth:`uavgym.envs.slung_load.SlungLoadBatch.period` runs.

:func:`integrate` is RK4 (:func:`uavgym.integrators.integrate_zoh`) over the model of
:mod:`uavgym.plants.slung_load` (the documented model, numpy, batch-first), one copy at a time;
``tests/test_slung_load.py`` checks the two against each other to 1e-12.
"""

from __future__ import annotations

import math

import numpy as np

from uavgym.kernels import njit


@njit
def derivatives(x, fx, fy, fz, M, m, l, g, out):
    """x_dot of one copy into ``out`` (10,) for the force f = u + w (the closed form of the plant module)."""
    a, b, ad, bd = x[3], x[4], x[8], x[9]
    sa, ca, sb, cb = math.sin(a), math.cos(a), math.sin(b), math.cos(b)
    qx, qz = sa * cb, -ca * cb
    qa_f = ca * cb * fx + sa * cb * fz
    qb_f = -sa * sb * fx + cb * fy + ca * sb * fz
    h = m / (M + m) * (M * l * (cb * cb * ad * ad + bd * bd) - (qx * fx + sb * fy + qz * fz))
    for c in range(5):
        out[c] = x[5 + c]
    out[5] = (fx + h * qx) / M
    out[6] = (fy + h * sb) / M
    out[7] = (fz + h * qz) / M - g
    out[8] = -qa_f / (M * l * cb * cb) + 2.0 * (sb / cb) * ad * bd
    out[9] = -qb_f / (M * l) - sb * cb * ad * ad


@njit
def integrate(x, u, w, load_mass, cable_length, out, quad_mass, gravity, period, substeps):
    """Advance every copy over one control period: ``substeps`` RK4 steps with ``u`` and ``w`` held.

    :param x: states (N, 10) at the start of the period
    :param u: applied forces (N, 3)
    :param w: disturbances (N, 3)
    :param quad_mass: m_Q (scalar)
    :param load_mass: m_L per copy (N,)
    :param cable_length: l per copy (N,)
    :param out: (N, 10) array that receives the states at the end of the period
    """
    h = period / substeps
    half = 0.5 * h
    sixth = h / 6.0
    xs, xk = np.empty(10), np.empty(10)
    k1, k2, k3, k4 = np.empty(10), np.empty(10), np.empty(10), np.empty(10)
    for i in range(x.shape[0]):
        fx, fy, fz = u[i, 0] + w[i, 0], u[i, 1] + w[i, 1], u[i, 2] + w[i, 2]
        m, l = load_mass[i], cable_length[i]
        for c in range(10):
            xs[c] = x[i, c]
        for _ in range(substeps):
            derivatives(xs, fx, fy, fz, quad_mass, m, l, gravity, k1)
            for c in range(10):
                xk[c] = xs[c] + half * k1[c]
            derivatives(xk, fx, fy, fz, quad_mass, m, l, gravity, k2)
            for c in range(10):
                xk[c] = xs[c] + half * k2[c]
            derivatives(xk, fx, fy, fz, quad_mass, m, l, gravity, k3)
            for c in range(10):
                xk[c] = xs[c] + h * k3[c]
            derivatives(xk, fx, fy, fz, quad_mass, m, l, gravity, k4)
            for c in range(10):
                xs[c] = xs[c] + sixth * (((k1[c] + 2.0 * k2[c]) + 2.0 * k3[c]) + k4[c])
        for c in range(10):
            out[i, c] = xs[c]
