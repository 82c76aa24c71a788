"""The attitude expert's ``act``, written once: :meth:`baselines.quadrotor_attitude.FiniteTimeBackstepping.act`
runs :func:`backstepping_act`, compiled with numba or, with kernels off, as this Python source.

One copy at a time, in one loop: the momentum disturbance observer, the virtual law, the finite-time
command filter, the control law and the compensation signals (the equations: the class docstring of
:class:`~baselines.quadrotor_attitude.FiniteTimeBackstepping`). At N = 1 a numpy ``act`` was ~70 small array
operations whose per-call overhead (not their arithmetic) was what it cost. ``tests/test_expert_kernels.py``
checks it over whole rollouts against a numpy writing of the same equations built from
:mod:`baselines.observers` and :mod:`baselines.command_filter` (to 1e-12: numpy's ``tan`` and ``power`` are
its own SIMD routines where this calls the C library's, and ``np.matmul`` sums with fused multiply-adds where
this sums the three products left to right).
"""

from __future__ import annotations

from uavgym.kernels import libm, njit
from uavgym.kernels.scalar import clip as saturate, sign

# layout of the ``params`` vector (see FiniteTimeBackstepping._kernel_args)
D1, D2, M1, M2, L1, L2, RHO1, RHO2, EPS1, EPS2, P, POWER, LIMIT, DT = range(14)
NUM_PARAMS = 14

LAWS = {"expert": 0, "printed": 1}
"""The control laws the kernel knows: ``"expert"``, alpha_d and the rate feedback of
:class:`~baselines.quadrotor_attitude.FiniteTimeBackstepping`; ``"printed"``, those of
:class:`~baselines.quadrotor_attitude.PrintedLawBackstepping` (the paper's laws as printed)."""
LAW_EXPERT, LAW_PRINTED = LAWS["expert"], LAWS["printed"]


@njit
def signed_power(x, power):
    """[x]^a = sign(x) |x|^a, as :func:`baselines.command_filter.signed_power`."""
    return sign(x) * abs(x) ** power


@njit
def signed_sqrt(x):
    """[x]^(1/2) (numpy computes ``|x| ** 0.5`` as a square root)."""
    return sign(x) * libm.sqrt(abs(x))


@njit
def mat_vec(m00, m01, m02, m10, m11, m12, m20, m21, m22, v0, v1, v2):
    """M v for one 3x3 matrix, each row summed left to right."""
    return (
        (m00 * v0 + m01 * v1) + m02 * v2,
        (m10 * v0 + m11 * v1) + m12 * v2,
        (m20 * v0 + m21 * v1) + m22 * v2,
    )


@njit
def backstepping_act(
    y, ref, last_input, first, fresh, J, params, law, has_limit,
    h_hat, integral, estimate, innovation, rate, x1, x2, kappa1, kappa2,
    estimate_out, tau,
):
    """One ``act`` of every copy: observer, virtual law, command filter, control law, compensation signals.

    :param y: measurements (N, 6): attitude, body rates
    :param ref: reference (N, 3, 3): value, first, second derivative
    :param last_input: input applied over the last period (N, 3)
    :param first: copies whose episode starts now (N,) bool
    :param fresh: copies reset since the last call (N,) bool; cleared here
    :param J: nominal inertia diagonal (3,)
    :param params: gains, filter limit and control period, laid out as the ``D1 ... DT`` indices
    :param law: :data:`LAW_EXPERT` or :data:`LAW_PRINTED`
    :param has_limit: False for the command filter without saturation (``params[LIMIT]`` is then not read)
    :param h_hat, integral, estimate, innovation, rate: the observer's state (N, 3); updated in place except
        ``estimate``, whose new value goes to ``estimate_out``
    :param x1, x2: the command filter's state (N, 3), updated in place
    :param kappa1, kappa2: the compensation signals (N, 3), updated in place
    :param tau: (N, 3) output, the torque command
    """
    d1, d2, m1, m2 = params[D1], params[D2], params[M1], params[M2]
    l1, l2, rho1, rho2 = params[L1], params[L2], params[RHO1], params[RHO2]
    eps1, eps2, p, power, limit, dt = params[EPS1], params[EPS2], params[P], params[POWER], params[LIMIT], params[DT]
    jx, jy, jz = J[0], J[1], J[2]
    for i in range(y.shape[0]):
        start = fresh[i] or first[i]
        fresh[i] = False
        phi, theta = y[i, 0], y[i, 1]
        wp, wq, wr = y[i, 3], y[i, 4], y[i, 5]
        sp, cp = libm.sin(phi), libm.cos(phi)
        st, ct, tt = libm.sin(theta), libm.cos(theta), libm.tan(theta)
        # W(Theta) (euler_rate_matrix); its first row is (1, sp tt, cp tt), W[1, 0] = W[2, 0] = 0
        w01, w02, w11, w12, w21, w22 = sp * tt, cp * tt, cp, -sp, sp / ct, cp / ct
        z1x, z1y, z1z = y[i, 0] - ref[i, 0, 0], y[i, 1] - ref[i, 0, 1], y[i, 2] - ref[i, 0, 2]
        # momentum J omega and gyroscopic torque omega x J omega
        hx, hy, hz = jx * wp, jy * wq, jz * wr
        gx = wq * hz - wr * hy
        gy = wr * hx - wp * hz
        gz = wp * hy - wq * hx
        # disturbance observer (MomentumDisturbanceObserver.start / update)
        mom = (hx, hy, hz)
        for j in range(3):
            if start:
                h_hat[i, j] = mom[j]
                integral[i, j] = 0.0
                kappa1[i, j] = 0.0
                kappa2[i, j] = 0.0
            else:
                h_hat[i, j] = h_hat[i, j] + dt * ((rate[i, j] + last_input[i, j]) + estimate[i, j])
                integral[i, j] = integral[i, j] + dt * innovation[i, j]
            inn = mom[j] - h_hat[i, j]
            estimate_out[i, j] = eps1 * inn + eps2 * integral[i, j]
            innovation[i, j] = inn
        rate[i, 0], rate[i, 1], rate[i, 2] = -gx, -gy, -gz
        # virtual law alpha_d = W^-1 rhs
        g1x, g1y, g1z = z1x - kappa1[i, 0], z1y - kappa1[i, 1], z1z - kappa1[i, 2]
        if law == LAW_EXPERT:
            rx = (ref[i, 1, 0] - d1 * z1x) - m1 * signed_power(g1x, power)
            ry = (ref[i, 1, 1] - d1 * z1y) - m1 * signed_power(g1y, power)
            rz = (ref[i, 1, 2] - d1 * z1z) - m1 * signed_power(g1z, power)
        else:
            rx = (ref[i, 1, 0] - m1 * signed_power(z1x, p)) - signed_power(g1x, power)
            ry = (ref[i, 1, 1] - m1 * signed_power(z1y, p)) - signed_power(g1y, power)
            rz = (ref[i, 1, 2] - m1 * signed_power(z1z, p)) - signed_power(g1z, power)
        ad = mat_vec(1.0, 0.0, -st, 0.0, cp, sp * ct, 0.0, -sp, cp * ct, rx, ry, rz)
        # command filter (FiniteTimeCommandFilter.start / step)
        a0 = a1 = a2 = 0.0
        ad0 = ad1 = ad2 = 0.0
        for j in range(3):
            target = saturate(ad[j], limit) if has_limit else ad[j]
            if start:
                x1[i, j] = target
                x2[i, j] = 0.0
            s1, s2 = x1[i, j], x2[i, j]
            x1_dot = -rho1 * signed_sqrt(s1 - target) + s2
            x2_dot = -rho2 * sign(s2 - x1_dot)
            if has_limit:
                a = saturate(s1, limit)
                a_dot = x1_dot if abs(s1) < limit else 0.0
            else:
                a = s1
                a_dot = x1_dot
            x1[i, j] = s1 + dt * x1_dot
            x2[i, j] = s2 + dt * x2_dot
            if j == 0:
                a0, ad0 = a, a_dot
            elif j == 1:
                a1, ad1 = a, a_dot
            else:
                a2, ad2 = a, a_dot
        alpha = (a0, a1, a2)
        alpha_dot = (ad0, ad1, ad2)
        # control law: W^T z1 (the columns of W)
        wz = mat_vec(1.0, 0.0, 0.0, w01, w11, w21, w02, w12, w22, z1x, z1y, z1z)
        gyro = (gx, gy, gz)
        jj = (jx, jy, jz)
        om = (wp, wq, wr)
        for j in range(3):
            z2 = om[j] - alpha[j]
            g2 = z2 - kappa2[i, j]
            if law == LAW_EXPERT:
                fb = d2 * z2 + m2 * signed_power(g2, power)
            else:
                fb = m2 * signed_power(g2, p) + signed_power(g2, power)
            tau[i, j] = (gyro[j] - estimate_out[i, j]) + jj[j] * ((alpha_dot[j] - fb) - wz[j])
        # compensation signals
        k1x, k1y, k1z = kappa1[i, 0], kappa1[i, 1], kappa1[i, 2]
        k2x, k2y, k2z = kappa2[i, 0], kappa2[i, 1], kappa2[i, 2]
        wk = mat_vec(
            1.0, w01, w02, 0.0, w11, w12, 0.0, w21, w22,
            (a0 - ad[0]) + k2x, (a1 - ad[1]) + k2y, (a2 - ad[2]) + k2z,
        )
        wtk = mat_vec(1.0, 0.0, 0.0, w01, w11, w21, w02, w12, w22, k1x, k1y, k1z)
        k1 = (k1x, k1y, k1z)
        k2 = (k2x, k2y, k2z)
        for j in range(3):
            k1_dot = (-d1 * k1[j] + wk[j]) - l1 * sign(k1[j])
            k2_dot = (-d2 * k2[j] - wtk[j]) - l2 * sign(k2[j])
            kappa1[i, j] = k1[j] + dt * k1_dot
            kappa2[i, j] = k2[j] + dt * k2_dot
