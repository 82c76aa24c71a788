"""The quadrotor attitude plant's control period, written once (compiled with numba, or run as Python).

:func:`step` is the whole period of :class:`uavgym.envs.quadrotor_attitude.QuadrotorAttitudeBatch`, copy by copy:
saturation (:func:`uavgym.kernels.scalar.clip`), ``substeps`` RK4 steps (:data:`rk4`, the one RK4 of
:mod:`uavgym.kernels.rk4`) of :func:`derivatives` with the torque held and the scenario's disturbance
(sinusoids ``d_i(t) = A_i sin(w_i t + phi_i)`` plus a held-out step) evaluated at each stage's time, the
termination code, the truth after the period and the observation of the new measurement. Its equations are
those of :mod:`uavgym.plants.quadrotor_attitude` (the documented model, numpy, batch-first), which
``tests/test_vector_env.py`` integrates with :func:`uavgym.integrators.integrate_zoh` to check this kernel (to
1e-12: the C library's ``tan`` here, numpy's SIMD ``tan`` there). :func:`integrate_zoh` is the RK4 part alone
(the benchmark's floor).
"""

from __future__ import annotations

import numpy as np

from uavgym.effects import disturbances as _disturbances
from uavgym.kernels import libm, njit, per_copy
from uavgym.kernels.rk4 import make_rk4
from uavgym.kernels.scalar import attitude_code, clip


@njit(inline=True)
def derivatives(x, w, out, i, args):
    """x_dot of copy ``i`` into ``out`` (6,) for the total torque ``w`` = sat(tau) + d (3,) (:func:`torque`);
    ``args`` = ``(J,)``, the inertia diagonals (N, 3); psi does not enter.

        Theta_dot = W(Theta) omega,   J omega_dot = -omega x (J omega) + sat(tau) + d
    """
    (J,) = args
    phi, theta, p, q, r = x[0], x[1], x[3], x[4], x[5]
    jx, jy, jz = J[i, 0], J[i, 1], J[i, 2]
    sp, cp = libm.sin(phi), libm.cos(phi)
    ct, tt = libm.cos(theta), libm.tan(theta)
    # W(Theta) omega, row by row (W[1, 0] = W[2, 0] = 0)
    out[0] = (p + (sp * tt) * q) + (cp * tt) * r
    out[1] = cp * q - sp * r
    out[2] = (sp / ct) * q + (cp / ct) * r
    # omega x (J omega)
    hx, hy, hz = jx * p, jy * q, jz * r
    gx = q * hz - r * hy
    gy = r * hx - p * hz
    gz = p * hy - q * hx
    out[3] = (w[0] - gx) / jx
    out[4] = (w[1] - gy) / jy
    out[5] = (w[2] - gz) / jz


disturbances = per_copy(_disturbances)
"""The disturbances' elementwise functions, compiled per copy."""


@njit
def sinusoid(dist, i, t):
    """d_i(t) = A_i sin(w_i t + phi_i) of copy ``i`` (``dist[i]`` rows: amplitude, angular frequency, phase;
    :func:`uavgym.effects.disturbances.sinusoid`)."""
    return (disturbances.sinusoid(dist[i, 0, 0], dist[i, 1, 0], dist[i, 2, 0], t),
            disturbances.sinusoid(dist[i, 0, 1], dist[i, 1, 1], dist[i, 2, 1], t),
            disturbances.sinusoid(dist[i, 0, 2], dist[i, 1, 2], dist[i, 2, 2], t))


@njit
def steps(step, step_time, i, t):
    """The step heights ``step[i]`` from ``step_time`` on (:func:`uavgym.effects.disturbances.step_value`)."""
    return (disturbances.step_value(step[i, 0], step_time[0], t),
            disturbances.step_value(step[i, 1], step_time[1], t),
            disturbances.step_value(step[i, 2], step_time[2], t))


@njit
def disturbance(dist, has_dist, step, step_time, has_step, i, t):
    """d(t) of copy ``i``: the sinusoids when ``has_dist`` plus the step when ``has_step`` (zero without)."""
    if has_dist:
        dx, dy, dz = sinusoid(dist, i, t)
        if has_step:
            sx, sy, sz = steps(step, step_time, i, t)
            return dx + sx, dy + sy, dz + sz
        return dx, dy, dz
    if has_step:
        return steps(step, step_time, i, t)
    return 0.0, 0.0, 0.0


@njit(inline=True)
def torque(t, w, i, args):
    """The total torque of copy ``i`` at time ``t`` into ``w`` (3,): the applied torque ``u[i]`` plus the
    disturbance (a zero disturbance is added too, as in the model: it turns -0.0 into +0.0); ``args`` =
    ``(u, dist, has_dist, step, step_time, has_step)`` (:func:`disturbance`)."""
    u, dist, has_dist, step, step_time, has_step = args
    dx, dy, dz = disturbance(dist, has_dist, step, step_time, has_step, i, t)
    w[0], w[1], w[2] = u[i, 0] + dx, u[i, 1] + dy, u[i, 2] + dz


rk4 = make_rk4(derivatives, 6, torque)
"""One control period of one copy, the torque held and the disturbance at the stage times
(:func:`uavgym.kernels.rk4.make_rk4`)."""


@njit
def integrate_zoh(x, u, J, dist, has_dist, t0, period, substeps, out):
    """Advance every copy over one control period: ``substeps`` RK4 steps with ``u`` held, under the sinusoidal
    disturbance alone (the RK4 part of :func:`step`).

    :param x: states (N, 6) at the start of the period
    :param u: applied (saturated) torques (N, 3), N m
    :param J: inertia diagonals (N, 3)
    :param dist: disturbance parameters (N, 3, 3): rows amplitude, angular frequency, phase per channel
    :param has_dist: False when the scenario has no disturbance (``dist`` is then not read)
    :param t0: times (N,) at the start of the period
    :param period: control period (s)
    :param substeps: RK4 steps per period
    :param out: (N, 6) array that receives the states at the end of the period
    """
    work, w = np.empty((5, 6)), np.empty((2, 3))
    forcing_args, rhs_args = (u, dist, has_dist, u, J[0], False), (J,)
    for i in range(x.shape[0]):
        for j in range(6):
            out[i, j] = x[i, j]
        rk4(out[i], i, t0[i], period, substeps, work, w, forcing_args, rhs_args)


@njit
def step(
    x, command, J, dist, step, t0, t, ref, x_out, applied, saturated, code, error, d_now, obs,
    has_dist, step_time, has_step, period, substeps, limit, max_tilt, max_rate, obs_scale, fine_scale,
):
    """One control period of every copy (saturation, RK4, termination, truth) and the observation after it.

    Per copy (first axis N; the arguments up to ``obs`` may be sliced by copies): the states ``x`` (N, 6) at
    the start of the period, the commanded torques ``command`` (N, 3), the plant inertias ``J`` (N, 3), the
    sinusoid parameters ``dist`` (N, 3, 3) (read when ``has_dist``), the step heights ``step`` (N, 3) (read
    when ``has_step``, with the step instants ``step_time`` (3,)), the times at the start ``t0`` and end ``t``
    of the period (N,), the reference after the period ``ref`` (N, 3, 3); the outputs: the new states, the
    applied torques and the saturation mask, the termination code (0 running, 1 non-finite, 2 tilt, 3 rate),
    the tracking error and the disturbance after the step, and the float32 observation of the new
    measurement. Shared: the control ``period`` (s) and its RK4 ``substeps``, the torque ``limit``, the
    envelope (``max_tilt``, ``max_rate``), the observation's per-entry scales ``obs_scale`` (18,) and the
    scales of its fine errors ``fine_scale`` (3,).
    """
    work, w = np.empty((5, 6)), np.empty((2, 3))
    forcing_args, rhs_args = (applied, dist, has_dist, step, step_time, has_step), (J,)
    for i in range(x.shape[0]):
        # actuator saturation
        ux, uy, uz = clip(command[i, 0], limit), clip(command[i, 1], limit), clip(command[i, 2], limit)
        applied[i, 0], applied[i, 1], applied[i, 2] = ux, uy, uz
        for j in range(3):
            saturated[i, j] = abs(command[i, j]) >= limit
        # the plant over the period
        s = x_out[i]
        for j in range(6):
            s[j] = x[i, j]
        rk4(s, i, t0[i], period, substeps, work, w, forcing_args, rhs_args)
        # termination code: 1 non-finite, else 2 tilt, else 3 rate
        code[i] = attitude_code(s, 0, 3, max_tilt, max_rate)
        # truth after the step
        for j in range(3):
            error[i, j] = s[j] - ref[i, 0, j]
        d_now[i, 0], d_now[i, 1], d_now[i, 2] = disturbance(dist, has_dist, step, step_time, has_step, i, t[i])
        # observation of the new measurement: [att, rate, ref, ref_rate, att - ref, last input] / scales
        for j in range(6):
            obs[i, j] = np.float32(s[j] / obs_scale[j])
        for j in range(3):
            obs[i, 6 + j] = np.float32(ref[i, 0, j] / obs_scale[6 + j])
            obs[i, 9 + j] = np.float32(ref[i, 1, j] / obs_scale[9 + j])
            obs[i, 12 + j] = np.float32(error[i, j] / obs_scale[12 + j])
        obs[i, 15] = np.float32(ux / obs_scale[15])
        obs[i, 16] = np.float32(uy / obs_scale[16])
        obs[i, 17] = np.float32(uz / obs_scale[17])
        for j in range(3):
            obs[i, 18 + j] = np.float32(np.arcsinh(error[i, j] / fine_scale[j]))
