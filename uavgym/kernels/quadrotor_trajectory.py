"""The 6-DOF quadrotor's control period, written once (compiled with numba, or run as Python).

:func:`step` is the whole period of :class:`~uavgym.envs.quadrotor_trajectory.QuadrotorTrajectoryBatch`, copy by copy: thrust
saturation about the middle of the range, paper 003's rotor mapping, RK4 (:data:`rk4`, the one RK4 of
:mod:`uavgym.kernels.rk4`) over :func:`derivatives` with the lumped disturbance
(:class:`~uavgym.effects.disturbances.PowerSinusoidSum`, plus a held-out step) evaluated at each stage's time,
the termination code, the truth and the observation of the new measurement. Its equations are those of
:mod:`uavgym.plants.quadrotor_trajectory` (the documented model, numpy, batch-first), which
``tests/test_kernels_other_plants.py`` integrates with :func:`uavgym.integrators.integrate_zoh` to check this
kernel (to 1e-12: ``sin^p`` is multiplied out here, numpy calls ``pow``).
"""

from __future__ import annotations

import numpy as np

from uavgym.effects import disturbances as _disturbances
from uavgym.kernels import libm, njit, per_copy
from uavgym.kernels.rk4 import make_rk4
from uavgym.kernels.scalar import attitude_code, clip


disturbances = per_copy(_disturbances)
"""The disturbances' elementwise functions, compiled per copy."""


@njit(inline=True)
def disturbance(t, out, i, args):
    """d1..d6 of copy ``i`` at time ``t`` into ``out`` (6,): ``PowerSinusoidSum.evaluate`` when ``has_dist``,
    plus the step heights ``step[i]`` from ``step_time`` on when ``has_step``
    (:func:`uavgym.effects.disturbances.step_value`); nothing
    is written without either (the RK4's forcing, :func:`uavgym.kernels.rk4.make_rk4`).

    ``args`` = ``(dist, has_dist, step, step_time, has_step, amp, freq, phase, power, decay_amplitude,
    decay_time)``: ``dist[i]`` rows gain, frequency factor, phase shift per channel; ``amp``, ``freq``,
    ``phase``, ``power`` the sum's terms.
    """
    dist, has_dist, step, step_time, has_step, amp, freq, phase, power, decay_amplitude, decay_time = args
    if has_dist:
        decay = decay_amplitude * libm.exp(-t / decay_time) * 1.0
        for c in range(out.shape[0]):
            s, d = dist[i, 1, c], dist[i, 2, c]
            total = decay
            last_arg, v = np.nan, 0.0
            for j in range(amp.shape[0]):
                arg = s * freq[j] * t + phase[j] + d
                if arg != last_arg:  # terms with the same argument (paper 003: sin t and sin^3 t) share the sine
                    v = libm.sin(arg)
                    last_arg = arg
                vp = v
                for _ in range(power[j] - 1):
                    vp = vp * v
                total = total + amp[j] * vp
            out[c] = dist[i, 0, c] * total
    if has_step:
        for c in range(out.shape[0]):
            height = disturbances.step_value(step[i, c], step_time[c], t)
            out[c] = out[c] + height if has_dist else height


@njit(inline=True)
def derivatives(x, w, out, i, args):
    """x_dot of copy ``i`` into ``out`` (12,): state ``x`` (12,), disturbance ``w`` (6,); ``args`` =
    ``(body, mass, J, g)``: body inputs U1..U4 ``body[i]``, mass ``mass[i]``, inertia diagonal ``J[i]``,
    gravity ``g``."""
    body, mass, J, g = args
    phi, theta, psi = x[3], x[4], x[5]
    p, q, r = x[9], x[10], x[11]
    u1, u2, u3, u4 = body[i, 0], body[i, 1], body[i, 2], body[i, 3]
    ix, iy, iz = J[i, 0], J[i, 1], J[i, 2]
    for j in range(6):
        out[j] = x[6 + j]
    cp, ct, cy = libm.cos(phi), libm.cos(theta), libm.cos(psi)
    sp, st, sy = libm.sin(phi), libm.sin(theta), libm.sin(psi)
    a = u1 / mass[i]
    out[6] = a * (cp * st * cy + sp * sy) + w[0]
    out[7] = a * (cp * st * sy - sp * cy) + w[1]
    out[8] = (a * (cp * ct) - g) + w[2]
    out[9] = (u2 / ix + (iy - iz) / ix * q * r) + w[3]
    out[10] = (u3 / iy + (iz - ix) / iy * p * r) + w[4]
    out[11] = (u4 / iz + (ix - iy) / iz * p * q) + w[5]


rk4 = make_rk4(derivatives, 12, disturbance)
"""One control period of one copy, the body inputs held and the disturbance at the stage times
(:func:`uavgym.kernels.rk4.make_rk4`)."""


@njit
def wrap_angle(a):
    """``(a + pi) % (2 pi) - pi`` (numpy's floor-mod, as Python's float ``%``)."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


@njit
def step(
    x, command, mass, J, dist, step, t0, t, ref_params, x_out, applied, saturated, body, code, ref_out, error, d_now, obs,
    center, half, arm, drag, gravity, has_dist, step_time, has_step, amp, freq, phase, power, decay_amplitude,
    decay_time, period, substeps, max_tilt, max_rate, max_position_error, obs_scale, fine_scale,
):
    """One control period of every copy (saturation, rotor mapping, RK4, termination, truth) and the
    observation after it. The arguments up to ``obs`` are per copy (first axis N; they may be sliced by copies).

    :param x: states (N, 12) at the start of the period
    :param command: rotor-thrust commands (N, 4), N
    :param center, half: middle and half-width of the thrust range per rotor (4,)
    :param arm, drag: L and L_tau of the rotor mapping
    :param mass, J: per-copy mass (N,) and inertia diagonals (N, 3)
    :param dist: disturbance parameters (N, 3, 6); ``has_dist`` False when the scenario has none
    :param step, step_time, has_step: the held-out step's heights (N, 6) and instants (6,), read when ``has_step``
    :param amp, freq, phase, power, decay_amplitude, decay_time: the disturbance's terms
    :param t0, t: times (N,) before and after the step
    :param ref_params: reference parameters (N, 5, 4) (``RampSinusoid.evaluate``)
    :param obs_scale: the observation's per-entry scales (18,) of its first 18 entries
    :param fine_scale: the scales (4,) of the fine errors ``asinh(e / s)``, the observation's last 4 entries
    Writes the new states, applied thrusts and saturation mask, body inputs U1..U4, the termination code
    (0 running, 1 non-finite, 2 tilt, 3 rate, 4 far), the reference after the step (N, 3, 4),
    the tracking error, the disturbance after the step and the float32 observation (N, 26).
    """
    n = x.shape[0]
    work, d_stage = np.empty((5, 12)), np.zeros((2, 6))  # the disturbance stays zero without one
    forcing_args = (dist, has_dist, step, step_time, has_step, amp, freq, phase, power, decay_amplitude, decay_time)
    rhs_args = (body, mass, J, gravity)
    for i in range(n):
        # actuator saturation about the middle of the range, rotor mapping
        for j in range(4):
            dev = command[i, j] - center[j]
            applied[i, j] = center[j] + clip(dev, half[j])
            saturated[i, j] = abs(dev) >= half[j]
        F1, F2, F3, F4 = applied[i, 0], applied[i, 1], applied[i, 2], applied[i, 3]
        u1 = F1 + F2 + F3 + F4
        u2 = (F4 - F2) * arm
        u3 = (F3 - F1) * arm
        u4 = (F1 + F3 - F2 - F4) * drag
        body[i, 0], body[i, 1], body[i, 2], body[i, 3] = u1, u2, u3, u4
        # the plant over the period: RK4 sub-steps with the inputs held
        xs = x_out[i]
        for j in range(12):
            xs[j] = x[i, j]
        t_last = rk4(xs, i, t0[i], period, substeps, work, d_stage, forcing_args, rhs_args)
        # the reference and the truth after the step
        ti = t[i]
        for c in range(4):
            a, w, ph, off, v = ref_params[i, 0, c], ref_params[i, 1, c], ref_params[i, 2, c], ref_params[i, 3, c], ref_params[i, 4, c]
            arg = w * ti + ph
            s, co = libm.sin(arg), libm.cos(arg)
            ref_out[i, 0, c] = off + v * ti + a * s
            ref_out[i, 1, c] = v + a * w * co
            ref_out[i, 2, c] = -a * w * w * s
        for c in range(3):
            error[i, c] = xs[c] - ref_out[i, 0, c]
        error[i, 3] = wrap_angle(xs[5] - ref_out[i, 0, 3])
        if has_dist or has_step:
            if ti != t_last:  # else d_stage[0] holds d(t) already (the last stage's time)
                disturbance(ti, d_stage[0], i, forcing_args)
            for c in range(6):
                d_now[i, c] = d_stage[0, c]
        else:
            for c in range(6):
                d_now[i, c] = 0.0
        # termination code: 1 non-finite, else 2 tilt, else 3 rate, else 4 far from the reference
        e0, e1, e2 = error[i, 0], error[i, 1], error[i, 2]
        code[i] = attitude_code(xs, 3, 9, max_tilt, max_rate)
        if code[i] == 0 and not (libm.sqrt((e0 * e0 + e1 * e1) + e2 * e2) <= max_position_error):
            code[i] = 4
        # observation of the new measurement (see QuadrotorTrajectoryBatch.observation)
        for c in range(3):
            obs[i, c] = np.float32(error[i, c] / obs_scale[c])
            obs[i, 3 + c] = np.float32((xs[6 + c] - ref_out[i, 1, c]) / obs_scale[3 + c])
        obs[i, 6] = np.float32(xs[3] / obs_scale[6])
        obs[i, 7] = np.float32(xs[4] / obs_scale[7])
        obs[i, 8] = np.float32(error[i, 3] / obs_scale[8])
        for c in range(3):
            obs[i, 9 + c] = np.float32(xs[9 + c] / obs_scale[9 + c])
            obs[i, 12 + c] = np.float32(ref_out[i, 1, c] / obs_scale[12 + c])
            obs[i, 15 + c] = np.float32(ref_out[i, 2, c] / obs_scale[15 + c])
        for j in range(4):
            obs[i, 18 + j] = np.float32((applied[i, j] - center[j]) / half[j])
            obs[i, 22 + j] = np.float32(np.arcsinh(error[i, j] / fine_scale[j]))
