"""The delay env's quadrotor plant over one control period with the input held, written once (compiled with
numba, or run as Python): what :meth:`uavgym.envs.quadrotor_delay.DelayBatch._integrate` runs.

:func:`integrate_quadrotor` is RK4 (:func:`uavgym.integrators.integrate_zoh`) over the rotational model (32)
and the altitude model (33) of :mod:`uavgym.plants.quadrotor_delay` (the documented model, numpy, batch-first),
with the delayed input and the disturbance held over the period, one copy at a time;
``tests/test_kernels_other_plants.py`` checks the two against each other to 1e-12.

The gyroscopic term enters as ``jr`` = J_r Omega, with Omega the signed rotor spin about body +z (body axes
x forward, y left, z up; rotors 1 and 3 spin about +z, 2 and 4 about -z), computed by
:func:`uavgym.plants.quadrotor_delay.rotor_speed_sum`: the torque -omega x J_r Omega e_z adds -jr theta_d to
I_x phi_dd and +jr phi_d to I_y theta_dd, as in (32).
"""

from __future__ import annotations

import math

import numpy as np

from uavgym.kernels import njit
from uavgym.plants.quadrotor_delay import GRAVITY


@njit
def derivatives(x, u, w, ix, iy, iz, mass, jr, out):
    """x_dot of (32)-(33) of one copy into ``out`` (8,); ``jr`` = J_r Omega of the copy (Omega the signed
    rotor spin about body +z, rad/s)."""
    p, q, r = x[3], x[4], x[5]
    out[0], out[1], out[2] = p, q, r
    out[3] = ((iy - iz) * q * r - jr * q + u[0] + w[0]) / ix
    out[4] = ((iz - ix) * r * p + jr * p + u[1] + w[1]) / iy
    out[5] = ((ix - iy) * p * q + u[2] + w[2]) / iz
    out[6] = x[7]
    out[7] = (math.cos(x[0]) * math.cos(x[1]) * u[3] + w[3]) / mass - GRAVITY


@njit
def integrate_quadrotor(x, u, w, inertia, mass, jr, out, period, substeps):
    """Advance every copy over one control period: ``substeps`` RK4 steps with ``u`` and ``w`` held.

    :param x: states (N, 8) at the start of the period
    :param u: delayed, saturated inputs (N, 4)
    :param w: input load disturbances (N, 4)
    :param inertia: (I_x, I_y, I_z) per copy (N, 3)
    :param mass: m per copy (N,)
    :param jr: J_r Omega per copy (N,) (kg m^2/s; Omega from
        :func:`uavgym.plants.quadrotor_delay.rotor_speed_sum`)
    :param out: (N, 8) array that receives the states at the end of the period
    """
    h = period / substeps
    half = 0.5 * h
    sixth = h / 6.0
    xs, xk = np.empty(8), np.empty(8)
    k1, k2, k3, k4 = np.empty(8), np.empty(8), np.empty(8), np.empty(8)
    for i in range(x.shape[0]):
        ui, wi = u[i], w[i]
        ix, iy, iz, m, j = inertia[i, 0], inertia[i, 1], inertia[i, 2], mass[i], jr[i]
        for c in range(8):
            xs[c] = x[i, c]
        for _ in range(substeps):
            derivatives(xs, ui, wi, ix, iy, iz, m, j, k1)
            for c in range(8):
                xk[c] = xs[c] + half * k1[c]
            derivatives(xk, ui, wi, ix, iy, iz, m, j, k2)
            for c in range(8):
                xk[c] = xs[c] + half * k2[c]
            derivatives(xk, ui, wi, ix, iy, iz, m, j, k3)
            for c in range(8):
                xk[c] = xs[c] + h * k3[c]
            derivatives(xk, ui, wi, ix, iy, iz, m, j, k4)
            for c in range(8):
                xs[c] = xs[c] + sixth * (((k1[c] + 2.0 * k2[c]) + 2.0 * k3[c]) + k4[c])
        for c in range(8):
            out[i, c] = xs[c]
