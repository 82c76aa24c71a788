"""The slung-load plant over one control period with the force and the disturbance held, written once
(compiled with numba, or run as Python): what :meth:`uavgym.envs.slung_load.SlungLoadBatch.period` runs.

:func:`integrate` is RK4 (:mod:`uavgym.kernels.rk4`, the arithmetic of :func:`uavgym.integrators.integrate_zoh`)
over the model of :mod:`uavgym.plants.slung_load` (the documented model, numpy, batch-first), one copy at a time;
``tests/test_slung_load.py`` checks the two against each other to 1e-12.
"""

from __future__ import annotations

import numpy as np

from uavgym.kernels import libm, njit
from uavgym.kernels.rk4 import make_rk4


@njit
def derivatives(x, fx, fy, fz, M, m, l, g, out):
    """x_dot of one copy into ``out`` (10,) for the force f = u + w (the closed form of the plant module)."""
    a, b, ad, bd = x[3], x[4], x[8], x[9]
    sa, ca, sb, cb = libm.sin(a), libm.cos(a), libm.sin(b), libm.cos(b)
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


@njit(inline=True)
def held_force_derivatives(x, forcing, out, i, args):
    """:func:`derivatives` of copy ``i`` in the form of :func:`uavgym.kernels.rk4.make_rk4`; ``args`` =
    ``(u, w, quad_mass, load_mass, cable_length, gravity)``: the force f = u[i] + w[i] held, the copy's
    payload mass and cable length; ``forcing`` (:func:`~uavgym.kernels.rk4.held`) is not read."""
    u, w, quad_mass, load_mass, cable_length, gravity = args
    derivatives(x, u[i, 0] + w[i, 0], u[i, 1] + w[i, 1], u[i, 2] + w[i, 2], quad_mass, load_mass[i],
                cable_length[i], gravity, out)


rk4 = make_rk4(held_force_derivatives, 10)
"""One control period of one copy with the force held (:func:`uavgym.kernels.rk4.make_rk4`)."""


@njit
def integrate(x, u, w, load_mass, cable_length, out, quad_mass, gravity, period, substeps):
    """Advance every copy over one control period: ``substeps`` RK4 steps (:data:`rk4`) with ``u`` and ``w`` held.

    :param x: states (N, 10) at the start of the period
    :param u: applied forces (N, 3)
    :param w: disturbances (N, 3)
    :param quad_mass: m_Q (scalar)
    :param load_mass: m_L per copy (N,)
    :param cable_length: l per copy (N,)
    :param out: (N, 10) array that receives the states at the end of the period
    """
    work, no_forcing = np.empty((5, 10)), np.empty((2, 0))
    rhs_args = (u, w, quad_mass, load_mass, cable_length, gravity)
    for i in range(x.shape[0]):
        for c in range(10):
            out[i, c] = x[i, c]
        rk4(out[i], i, 0.0, period, substeps, work, no_forcing, (), rhs_args)
