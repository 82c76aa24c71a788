"""The delay env's quadrotor plant over one control period with the input held, written once (compiled with
numba, or run as Python): what :meth:`uavgym.envs.quadrotor_delay.QuadrotorDelayBatch._integrate` runs.

:func:`integrate_quadrotor` is RK4 (:mod:`uavgym.kernels.rk4`, the arithmetic of
:func:`uavgym.integrators.integrate_zoh`) over the rotational model (32) and the altitude model (33) of
:mod:`uavgym.plants.quadrotor_delay` (the documented model, numpy, batch-first), with the delayed input and
the disturbance held over the period, one copy at a time;
``tests/test_kernels_other_plants.py`` checks the two against each other to 1e-12.

The gyroscopic term enters as ``jr`` = J_r Omega, with Omega the signed rotor spin about body +z (body axes
x forward, y left, z up; rotors 1 and 3 spin about +z, 2 and 4 about -z), computed by
:func:`uavgym.plants.quadrotor_delay.rotor_speed_sum`: the torque -omega x J_r Omega e_z adds -jr theta_d to
I_x phi_dd and +jr phi_d to I_y theta_dd, as in (32).
"""

from __future__ import annotations

import numpy as np

from uavgym.kernels import libm, njit
from uavgym.kernels.rk4 import make_rk4
from uavgym.plants.quadrotor_delay import GRAVITY


@njit(inline=True)
def derivatives(x, forcing, out, i, args):
    """x_dot of (32)-(33) of copy ``i`` into ``out`` (8,); ``args`` = ``(u, w, inertia, mass, jr)``: its held
    input ``u[i]`` and disturbance ``w[i]`` (4,), inertias ``inertia[i]`` (3,), mass ``mass[i]`` and
    ``jr[i]`` = J_r Omega (Omega the signed rotor spin about body +z, rad/s); ``forcing`` (the RK4's,
    :func:`uavgym.kernels.rk4.held`) is not read."""
    u, w, inertia, mass, jr = args
    ix, iy, iz = inertia[i, 0], inertia[i, 1], inertia[i, 2]
    p, q, r, j = x[3], x[4], x[5], jr[i]
    out[0], out[1], out[2] = p, q, r
    out[3] = ((iy - iz) * q * r - j * q + u[i, 0] + w[i, 0]) / ix
    out[4] = ((iz - ix) * r * p + j * p + u[i, 1] + w[i, 1]) / iy
    out[5] = ((ix - iy) * p * q + u[i, 2] + w[i, 2]) / iz
    out[6] = x[7]
    out[7] = (libm.cos(x[0]) * libm.cos(x[1]) * u[i, 3] + w[i, 3]) / mass[i] - GRAVITY


rk4 = make_rk4(derivatives, 8)
"""One control period of one copy with the input and the disturbance held (:func:`uavgym.kernels.rk4.make_rk4`)."""


@njit
def integrate_quadrotor(x, u, w, inertia, mass, jr, out, period, substeps):
    """Advance every copy over one control period: ``substeps`` RK4 steps (:data:`rk4`) with ``u`` and ``w`` held.

    :param x: states (N, 8) at the start of the period
    :param u: delayed, saturated inputs (N, 4)
    :param w: input load disturbances (N, 4)
    :param inertia: (I_x, I_y, I_z) per copy (N, 3)
    :param mass: m per copy (N,)
    :param jr: J_r Omega per copy (N,) (kg m^2/s; Omega from
        :func:`uavgym.plants.quadrotor_delay.rotor_speed_sum`)
    :param out: (N, 8) array that receives the states at the end of the period
    """
    work, no_forcing = np.empty((5, 8)), np.empty((2, 0))
    rhs_args = (u, w, inertia, mass, jr)
    for i in range(x.shape[0]):
        for c in range(8):
            out[i, c] = x[i, c]
        rk4(out[i], i, 0.0, period, substeps, work, no_forcing, (), rhs_args)
