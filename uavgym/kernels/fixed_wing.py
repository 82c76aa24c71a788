"""Kernel of the fixed-wing plant: RK4 over one control period with the moment held.

Numpy twin (the specification; ``tests/test_fixed_wing.py`` compares the two to 1e-12):
:func:`integrate_fixed_wing` is :func:`uavgym.integrators.integrate_zoh` over
:func:`uavgym.plants.fixed_wing.derivatives` with the 1-cosine gust and paper 001's d2 evaluated at each RK4
stage's time and the Dryden gust held, as :meth:`uavgym.envs.fixed_wing.FixedWingBatch.step` calls it. It
repeats the twin's arithmetic one copy at a time. Importing this module imports numba.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from uavgym.kernels import njit
from uavgym.plants.fixed_wing import GRAVITY, FixedWingParams, trim


@lru_cache(maxsize=32)
def pack(params: FixedWingParams) -> np.ndarray:
    """The airframe as the flat float array the kernel reads (order: see :func:`derivatives`), cached per
    params (do not write to it)."""
    p = params
    return np.array([
        p.mass, p.wing_area, p.span, p.chord, p.CL0, p.CL_alpha, p.CD0, np.pi * p.oswald * p.aspect_ratio,
        p.CY_beta, p.Cm0, p.Cm_alpha, p.Cm_q, p.Cl_beta, p.Cl_p, p.Cl_r, p.Cn_beta, p.Cn_p, p.Cn_r,
        p.inertia[0], p.inertia[1], p.inertia[2], p.inertia[3], trim(p).thrust, p.throttle_gain,
        p.trim_airspeed, p.thrust_max,
    ])


@njit
def derivatives(x, m, g, d2, P, Ji, out):
    """x_dot of one copy into ``out`` (12,): states ``x`` (12,), moments ``m``, gust ``g``, d2 (3,) each."""
    mass, S, b, c = P[0], P[1], P[2], P[3]
    u, v, w = x[3], x[4], x[5]
    ur, vr, wr = u - g[0], v - g[1], w - g[2]
    va = math.sqrt(ur * ur + vr * vr + wr * wr)
    alpha = math.atan2(wr, ur)
    beta = math.asin(min(max(vr / va, -1.0), 1.0))
    T = min(max(P[22] + mass * P[23] * (P[24] - va), 0.0), P[25])
    temperature = 288.15 - 0.0065 * (-x[2])
    rho = 1.225 * (temperature / 288.15) ** (9.80665 / (287.053 * 0.0065) - 1.0)
    qs = 0.5 * rho * va**2 * S
    CL = P[4] + P[5] * alpha
    D = qs * (P[6] + CL**2 / P[7])
    Y = qs * P[8] * beta
    L = qs * CL
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    phi, theta, psi = x[6], x[7], x[8]
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    mg = mass * GRAVITY
    fx = -ca * cb * D - ca * sb * Y + sa * L + T - mg * st
    fy = -sb * D + cb * Y + mg * sf * ct
    fz = -sa * cb * D - sa * sb * Y - ca * L + mg * cf * ct
    pr, qr, rr = x[9], x[10], x[11]
    hb, hc = b / (2.0 * va), c / (2.0 * va)
    la = qs * b * (P[12] * beta + P[13] * hb * pr + P[14] * hb * rr)
    ma = qs * c * (P[9] + P[10] * alpha + P[11] * hc * qr)
    na = qs * b * (P[15] * beta + P[16] * hb * pr + P[17] * hb * rr)
    jx, jy, jz, jxz = P[18], P[19], P[20], P[21]
    hx, hy, hz = jx * pr - jxz * rr, jy * qr, jz * rr - jxz * pr
    mx = la + m[0] - (qr * hz - rr * hy)
    my = ma + m[1] - (rr * hx - pr * hz)
    mz = na + m[2] - (pr * hy - qr * hx)
    out[0] = ct * cp * u + (sf * st * cp - cf * sp) * v + (cf * st * cp + sf * sp) * w
    out[1] = ct * sp * u + (sf * st * sp + cf * cp) * v + (cf * st * sp - sf * cp) * w
    out[2] = -st * u + sf * ct * v + cf * ct * w
    out[3] = rr * v - qr * w + fx / mass
    out[4] = pr * w - rr * u + fy / mass
    out[5] = qr * u - pr * v + fz / mass
    tt = st / ct
    out[6] = pr + tt * (qr * sf + rr * cf)
    out[7] = qr * cf - rr * sf
    out[8] = (qr * sf + rr * cf) / ct
    out[9] = Ji[0, 0] * mx + Ji[0, 2] * mz + d2[0]
    out[10] = Ji[1, 1] * my + d2[1]
    out[11] = Ji[2, 0] * mx + Ji[2, 2] * mz + d2[2]


@njit
def _effects(s, held, gust, duration, sines, g, d2):
    """The gust ``g`` and d2 ``d2`` (3,) of one copy at time ``s``: held turbulence plus the 1-cosine gust
    (``gust`` = (A_u, A_v, A_w, t0), ignored when ``duration`` <= 0), and the sum of the d2 sinusoids
    ``sines`` (S, 3, 3): rows amplitude, frequency, phase."""
    shape = 0.0
    if duration > 0.0:
        z = (s - gust[3]) / duration
        if z >= 0.0 and z <= 1.0:
            shape = 0.5 * (1.0 - math.cos(2.0 * np.pi * z))
    for k in range(3):
        g[k] = held[k] + gust[k] * shape if duration > 0.0 else held[k]
        total = 0.0
        for j in range(sines.shape[0]):
            total = total + sines[j, 0, k] * math.sin(sines[j, 1, k] * s + sines[j, 2, k])
        d2[k] = total


@njit
def integrate_fixed_wing(x, moment, held, gust, duration, sines, t0, period, substeps, P, Ji, out):
    """Advance every copy over one control period: ``substeps`` RK4 steps with ``moment`` held.

    :param x: states (N, 12) at the start of the period
    :param moment: applied (saturated) moments (N, 3)
    :param held: the Dryden gust held over the period (N, 3)
    :param gust: per-copy 1-cosine gust parameters (N, 4) (A_u, A_v, A_w, t0)
    :param duration: the gust's duration (s); <= 0 for no 1-cosine gust
    :param sines: per-copy d2 sinusoids (N, S, 3, 3)
    :param t0: the copies' times at the start of the period (N,)
    :param P: :func:`pack` of the airframe
    :param Ji: :func:`uavgym.plants.fixed_wing.inverse_inertia`
    :param out: (N, 12) array that receives the states at the end of the period
    """
    h = period / substeps
    sixth = h / 6.0
    xs, xk = np.empty(12), np.empty(12)
    k1, k2, k3, k4 = np.empty(12), np.empty(12), np.empty(12), np.empty(12)
    g, d2 = np.empty(3), np.empty(3)
    for i in range(x.shape[0]):
        for c in range(12):
            xs[c] = x[i, c]
        for step in range(substeps):
            tau = step * h
            _effects(t0[i] + tau, held[i], gust[i], duration, sines[i], g, d2)
            derivatives(xs, moment[i], g, d2, P, Ji, k1)
            for c in range(12):
                xk[c] = xs[c] + 0.5 * h * k1[c]
            _effects(t0[i] + (tau + 0.5 * h), held[i], gust[i], duration, sines[i], g, d2)
            derivatives(xk, moment[i], g, d2, P, Ji, k2)
            for c in range(12):
                xk[c] = xs[c] + 0.5 * h * k2[c]
            derivatives(xk, moment[i], g, d2, P, Ji, k3)
            for c in range(12):
                xk[c] = xs[c] + h * k3[c]
            _effects(t0[i] + (tau + h), held[i], gust[i], duration, sines[i], g, d2)
            derivatives(xk, moment[i], g, d2, P, Ji, k4)
            for c in range(12):
                xs[c] = xs[c] + sixth * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c])
        for c in range(12):
            out[i, c] = xs[c]


@njit
def derivatives_batch(x, moment, gust, d2, P, Ji, out):
    """:func:`uavgym.plants.fixed_wing.derivatives` of every copy (N, 12) into ``out``, thrust from the
    autothrottle."""
    for i in range(x.shape[0]):
        derivatives(x[i], moment[i], gust[i], d2[i], P, Ji, out[i])
