"""Paper 003's five controllers, ``act`` written once: :meth:`baselines.quadrotor_trajectory.dual_loop.DualLoopController.act`
(and so :class:`~baselines.quadrotor_trajectory.NPBSSM`, ``ITBSSM``, ``ABS``, ``EVBSSM``, ``CLBS``) runs
:func:`dual_loop_act`, compiled with numba or, with kernels off (:func:`uavgym.kernels.enabled`) or
``use_kernel = False``, as this Python source.

Design: one kernel for all five, the shared structure written once and the channel law picked by a law id.
:func:`dual_loop_act` is the dual loop of :mod:`baselines.quadrotor_trajectory.dual_loop` for one copy at a time
(disturbance observer, position loop with the acceleration envelope and conditional integration, decoupling,
attitude-command filter, attitude loop, mixer with attitude priority); at each channel it calls
:func:`law_start` and :func:`law_command`, which dispatch on the law id (:data:`LAWS`) to one small function
per law (:func:`npbssm`, :func:`itbssm`, :func:`abs_law`, :func:`evbssm`, :func:`clbs`). The id is an
argument, not a compile-time constant, so the five controllers share one compiled function (one compilation,
one cache entry). Each law has at most one state per channel (NPBSSM's and ITBSSM's integral, ABS's
theta_hat, CLBS's funnel start rho0; none for EVBSSM), so a loop's law state is one (N, 3) array, and its
gains are one vector laid out as :data:`GAIN_FIELDS` (the gains dataclass's field names, in that order).

The equations are the docstrings of the numpy classes (:class:`~baselines.quadrotor_trajectory.npbssm.NPBSSMLaw`,
:class:`~baselines.quadrotor_trajectory.npbssm.PredefinedTimeDisturbanceObserver`, the laws of
:mod:`baselines.quadrotor_trajectory.rivals`, :class:`~baselines.quadrotor_trajectory.dual_loop.AttitudeCommandFilter`,
:func:`~baselines.quadrotor_trajectory.dual_loop.allocate_thrusts`); their numpy methods stay as the test oracle:
``tests/test_expert_kernels.py`` writes the dual loop in numpy from them and checks this kernel against it
(to 1e-12: numpy's ``power``, ``exp``, ``arctan`` and ``tanh`` are its own SIMD routines where this calls the
C library's; every sum and product is in numpy's order, and ``|x| ** 0.5`` is a square root as in numpy).
With numpy's SIMD routines off (``NPY_DISABLE_CPU_FEATURES`` listing the AVX, AVX2/FMA3 and AVX-512 features)
numpy calls the C library too, and the numpy writing gives paper 003's reproduction byte for byte as this
kernel does; with them on, every closed-loop run on the env's scenarios is still numpy's bit for bit but
ITBSSM's on ``paper``, whose fractional powers of sliding variables that cross zero amplify the last-bit
differences to 3e-8 m over 20 s (measured). ABS, EVBSSM and CLBS fly numpy's trajectories bit for bit.

Cost: ~4-5 us an act at N = 1 (numpy: 125-280 us); at N = 4096 NPBSSM's ~54 scalar ``pow`` / ``tanh`` calls a
copy cost about what numpy's vectorised ones do (~4 ms an act either way), the rivals half of numpy's.
"""

from __future__ import annotations

import numpy as np

from uavgym.kernels import libm, njit
from uavgym.kernels.quadrotor_trajectory import wrap_angle
from uavgym.kernels.scalar import clip, sign

LAWS = {"npbssm": 0, "itbssm": 1, "abs": 2, "evbssm": 3, "clbs": 4}
"""The channel laws the kernel knows (a law class's ``kernel_law`` names one)."""
NPBSSM, ITBSSM, ABS, EVBSSM, CLBS = (LAWS[k] for k in ("npbssm", "itbssm", "abs", "evbssm", "clbs"))

GAIN_FIELDS = {
    NPBSSM: ("k1", "k2", "alpha", "gamma", "Tc", "lambda1", "lambda2", "v1", "v2"),
    ITBSSM: ("c1", "c2", "c3", "rho", "k_s", "k", "phi"),
    ABS: ("c1", "c2", "gamma_a"),
    EVBSSM: ("c1", "c2", "k", "delta0", "a", "p", "phi"),
    CLBS: ("c1", "c2", "rho_inf", "rate", "rho0_factor", "rho0_min"),
}
"""The layout of a loop's gain vector per law: these fields of its gains dataclass, in this order, then the
law class's ``kernel_constants`` (CLBS: :data:`~baselines.quadrotor_trajectory.rivals.XI_LIMIT`)."""

OBSERVER_FIELDS = ("iota", "zeta", "eta", "beta", "k_l", "k_r", "l", "r")
"""The layout of the observer's gain vector: these fields of :class:`~baselines.quadrotor_trajectory.npbssm.ObserverGains`."""

# layout of the ``params`` vector (see DualLoopController._build_kernel_args)
MASS, GRAVITY, IX, IY, IZ, ARM, DRAG, THRUST_MIN, THRUST_MAX, DT, FILTER_OMEGA, MAX_TILT, MIN_VERTICAL = range(13)
NUM_PARAMS = 13


@njit
def power(x, a):
    """x ** a for x >= 0 as numpy computes it for a scalar exponent: a square root for a = 0.5, else ``pow``."""
    if a == 0.5:
        return libm.sqrt(x)
    return x**a


@njit
def signed_power(x, a):
    """[x]^a = sign(x) |x|^a, as :func:`baselines.command_filter.signed_power`."""
    return sign(x) * power(abs(x), a)


@njit
def smooth_power(s, gamma, v):
    """q(s) = s^2 / (s^2 + v) sig^(1-gamma)(s), as :func:`baselines.quadrotor_trajectory.npbssm._smooth_power`."""
    return sign(s) * power(abs(s), 3.0 - gamma) / (s * s + v)


@njit
def smooth_power_slope(s, gamma, v):
    """q'(s) of :func:`smooth_power`, as :func:`baselines.quadrotor_trajectory.npbssm._smooth_power`."""
    a = abs(s)
    den = s * s + v
    return (3.0 - gamma) * power(a, 2.0 - gamma) / den - 2.0 * power(a, 4.0 - gamma) / (den * den)


@njit(inline=True)
def npbssm(e, e_dot, r_ddot, d_hat, integral, g):
    """NPBSSM's commanded acceleration v and the integrand sig^alpha(e) of its integral, one channel
    (:class:`~baselines.quadrotor_trajectory.npbssm.NPBSSMLaw`)."""
    k1, k2, alpha, gamma, tc, lambda1, lambda2, v1, v2 = g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8]
    c = np.pi / (2.0 * gamma * tc)
    sig_a = signed_power(e, alpha)
    s1 = k1 * e + k2 * integral
    s1_dot = k1 * e_dot + k2 * sig_a
    s2d = -c * (lambda1 * signed_power(s1, 1.0 + gamma) + smooth_power(s1, gamma, v1))
    ds2d = -c * (lambda1 * (1.0 + gamma) * power(abs(s1), gamma) + smooth_power_slope(s1, gamma, v1))
    s2d_dot = ds2d * s1_dot
    s2 = s1_dot - s2d
    reach = -c * (lambda2 * signed_power(s2, 1.0 + gamma) + smooth_power(s2, gamma, v2))
    v = (r_ddot - d_hat - (k2 * alpha / k1) * power(abs(e), alpha - 1.0) * e_dot
         + (s2d_dot - s1 + reach) / k1)
    return v, sig_a


@njit(inline=True)
def itbssm(e, e_dot, r_ddot, integral, g):
    """ITBSSM's v and the integrand sig^rho(e2), one channel (:class:`~baselines.quadrotor_trajectory.rivals.ITBSSMLaw`)."""
    c1, c3, rho, k_s, k, phi = g[0], g[2], g[3], g[4], g[5], g[6]
    e2 = e_dot + c1 * e
    p = signed_power(e2, rho)
    s = e2 + c3 * integral
    return r_ddot - c1 * e_dot - e - c3 * p - k_s * s - k * clip(s / phi, 1.0), p


@njit(inline=True)
def abs_law(e, e_dot, r_ddot, theta_hat, g):
    """ABS's v and the adaptation rate gamma_a e2, one channel (:class:`~baselines.quadrotor_trajectory.rivals.ABSLaw`)."""
    c1, c2, gamma_a = g[0], g[1], g[2]
    e2 = e_dot + c1 * e
    return r_ddot - c1 * e_dot - e - c2 * e2 - theta_hat, gamma_a * e2


@njit(inline=True)
def evbssm(e, e_dot, r_ddot, g):
    """EVBSSM's v, one channel (:class:`~baselines.quadrotor_trajectory.rivals.EVBSSMLaw`)."""
    c1, c2, k, delta0, a, p, phi = g[0], g[1], g[2], g[3], g[4], g[5], g[6]
    s = e_dot + c1 * e
    n = delta0 + (1.0 - delta0) * libm.exp(-a * power(abs(s), p))
    return r_ddot - c1 * e_dot - e - c2 * s - k / n * clip(s / phi, 1.0)


@njit(inline=True)
def clbs(e, e_dot, r_ddot, rho0, t, g):
    """CLBS's v, one channel, at time ``t`` of the funnel started at rho0
    (:class:`~baselines.quadrotor_trajectory.rivals.CLBSLaw`; g[6] is the clip of |e / rho|)."""
    c1, c2, rho_inf, rate, xi_limit = g[0], g[1], g[2], g[3], g[6]
    decay = libm.exp(-rate * t)
    span = rho0 - rho_inf
    rho = span * decay + rho_inf
    rho_dot = -rate * span * decay
    rho_ddot = rate * rate * span * decay
    xi = clip(e / rho, xi_limit)
    one = 1.0 - xi * xi
    eps = libm.atanh(xi)
    xi_dot = (e_dot - xi * rho_dot) / rho
    ed_d = xi * rho_dot - c1 * rho * one * eps
    ed_d_dot = (xi_dot * rho_dot + xi * rho_ddot
                - c1 * (rho_dot * one * eps - 2.0 * rho * xi * xi_dot * eps + rho * xi_dot))
    e2 = e_dot - ed_d
    return r_ddot + ed_d_dot - c2 * e2 - eps / (rho * one)


@njit(inline=True)
def law_start(law, e, g):
    """The law state of one channel at the start of an episode (error ``e``): zero, or CLBS's funnel start
    rho0 = rho0_factor |e| + rho0_min."""
    if law == CLBS:
        return g[4] * abs(e) + g[5]
    return 0.0


@njit(inline=True)
def law_command(law, e, e_dot, r_ddot, d_hat, state, t, g):
    """(v, rate) of law ``law`` on one channel: the commanded acceleration and the rate of the law state
    (0 for the laws whose state does not integrate, EVBSSM and CLBS)."""
    if law == NPBSSM:
        return npbssm(e, e_dot, r_ddot, d_hat, state, g)
    if law == ITBSSM:
        return itbssm(e, e_dot, r_ddot, state, g)
    if law == ABS:
        return abs_law(e, e_dot, r_ddot, state, g)
    if law == EVBSSM:
        return evbssm(e, e_dot, r_ddot, g), 0.0
    return clbs(e, e_dot, r_ddot, state, t, g), 0.0


@njit
def law_advance(law, state, rate, hold, dt):
    """The law state one period on (forward Euler), held where ``hold``; EVBSSM's and CLBS's stay."""
    if law == EVBSSM or law == CLBS:
        return state
    return state + dt * (0.0 if hold else rate)


@njit
def minimum(a, b):
    """np.minimum of two floats (a NaN wins)."""
    return a if (a <= b or a != a) else b


@njit
def maximum(a, b):
    """np.maximum of two floats (a NaN wins)."""
    return a if (a >= b or a != a) else b


@njit(inline=True)
def observe(i, start, y, last_input, params, og, xi, estimate, previous):
    """The disturbance observer of copy ``i``: xi over the last period under the applied thrusts (unless
    ``start``), then D_hat at the measurement ``y[i]`` into ``estimate[i]`` (zero at a start), and ``y[i]``
    kept as the last measurement (:meth:`~baselines.quadrotor_trajectory.npbssm.PredefinedTimeDisturbanceObserver.update`)."""
    iota, zeta, eta, beta, k_l, k_r, l, r = og[0], og[1], og[2], og[3], og[4], og[5], og[6], og[7]
    if not start:
        # thrusts_to_inputs, then accelerations(previous, U) of uavgym.plants.quadrotor_trajectory
        F1, F2, F3, F4 = last_input[i, 0], last_input[i, 1], last_input[i, 2], last_input[i, 3]
        arm, drag = params[ARM], params[DRAG]
        u1 = F1 + F2 + F3 + F4
        u2, u3, u4 = (F4 - F2) * arm, (F3 - F1) * arm, (F1 + F3 - F2 - F4) * drag
        ix, iy, iz = params[IX], params[IY], params[IZ]
        phi, theta, psi = previous[i, 3], previous[i, 4], previous[i, 5]
        p, q, rr = previous[i, 9], previous[i, 10], previous[i, 11]
        cp, ct, cy = libm.cos(phi), libm.cos(theta), libm.cos(psi)
        sp, st, sy = libm.sin(phi), libm.sin(theta), libm.sin(psi)
        a = u1 / params[MASS]
        f = (a * (cp * st * cy + sp * sy), a * (cp * st * sy - sp * cy), a * (cp * ct) - params[GRAVITY],
             u2 / ix + (iy - iz) / ix * q * rr, u3 / iy + (iz - ix) / iy * p * rr, u4 / iz + (ix - iy) / iz * p * q)
        dt = params[DT]
        for c in range(6):
            xi[i, c] = xi[i, c] + dt * (f[c] + estimate[i, c])
    for c in range(6):
        v = y[i, 6 + c]
        if start:
            xi[i, c] = v
        sigma = v - xi[i, c]
        d = (iota * sigma + zeta * libm.tanh(eta * sigma / (abs(sigma) + beta))
             + k_l * signed_power(sigma, l) + k_r * signed_power(sigma, r))
        estimate[i, c] = 0.0 if start else d
    for c in range(12):
        previous[i, c] = y[i, c]


@njit
def dual_loop_act(law, has_observer, y, ref, t, last_input, first, fresh, params, lo, hi, position_gains,
                  attitude_gains, position_state, attitude_state, filter_c, filter_c_dot, observer_gains, xi,
                  estimate, previous, attitude_command, out):
    """One ``act`` of every copy: the steps 1-5 of :mod:`baselines.quadrotor_trajectory.dual_loop` with law ``law``.

    :param law: a value of :data:`LAWS`
    :param has_observer: run the disturbance observer (NPBSSM); else D_hat = 0 and its arrays are not touched
    :param y: measurements (N, 12): position, attitude, their rates
    :param ref: reference (N, 3, 4): x, y, z, psi and their two derivatives
    :param t: the copies' times (N,), s
    :param last_input: thrusts applied over the last period (N, 4)
    :param first: copies whose episode starts now (N,) bool
    :param fresh: copies reset since the last call (N,) bool; cleared here
    :param params: the nominal model, control period and structure constants, laid out as ``MASS ... MIN_VERTICAL``
    :param lo, hi: the acceleration envelope (3,) (:func:`~baselines.quadrotor_trajectory.dual_loop.acceleration_envelope`)
    :param position_gains, attitude_gains: each loop's gains, laid out as ``GAIN_FIELDS[law]``
    :param position_state, attitude_state: each loop's law state (N, 3), updated in place
    :param filter_c, filter_c_dot: the attitude-command filter's state (N, 2), updated in place
    :param observer_gains: laid out as :data:`OBSERVER_FIELDS`
    :param xi, estimate: the observer's state and D_hat (N, 6); ``previous`` the last measurement (N, 12)
    :param attitude_command: the filtered attitude command [phi_c, theta_c, psi_d] (N, 3), written
    :param out: (N, 4) output, the rotor thrusts F1..F4
    """
    dt, mass, g = params[DT], params[MASS], params[GRAVITY]
    ix, iy, iz = params[IX], params[IY], params[IZ]
    max_tilt, w = params[MAX_TILT], params[FILTER_OMEGA]
    center = np.empty(3)
    half = np.empty(3)
    for j in range(3):
        center[j] = 0.5 * (lo[j] + hi[j])
        half[j] = 0.5 * (hi[j] - lo[j])
    u = np.empty(3)
    d_hat = np.zeros(6)
    att_ref = np.empty(3)
    att_ref_dot = np.empty(3)
    att_ref_ddot = np.empty(3)
    torque = np.empty(3)
    f_tau = np.empty(4)
    for i in range(y.shape[0]):
        start = fresh[i] or first[i]
        fresh[i] = False
        if has_observer:
            observe(i, start, y, last_input, params, observer_gains, xi, estimate, previous)
            for c in range(6):
                d_hat[c] = estimate[i, c]

        # 1. position loop
        for j in range(3):
            e = y[i, j] - ref[i, 0, j]
            e_dot = y[i, 6 + j] - ref[i, 1, j]
            if start:
                position_state[i, j] = law_start(law, e, position_gains)
            v, rate = law_command(law, e, e_dot, ref[i, 2, j], d_hat[j], position_state[i, j], t[i],
                                  position_gains)
            a = center[j] + clip(v - center[j], half[j])
            clipped = abs(v - center[j]) > half[j]  # not a != v: center + (v - center) can miss v by rounding
            position_state[i, j] = law_advance(law, position_state[i, j], rate, clipped, dt)
            u[j] = mass * a
        u[2] = maximum(u[2] + mass * g, params[MIN_VERTICAL] * mass * g)

        # 2. decoupling
        psi_d = ref[i, 0, 3]
        cy, sy = libm.cos(psi_d), libm.sin(psi_d)
        theta_d = libm.atan((u[0] * cy + u[1] * sy) / u[2])
        phi_d = libm.atan(libm.cos(theta_d) * (u[0] * sy - u[1] * cy) / u[2])
        tilt = (clip(phi_d, max_tilt), clip(theta_d, max_tilt))
        thrust = u[2] / (libm.cos(tilt[0]) * libm.cos(tilt[1]))

        # 3. attitude-command filter
        for k in range(2):
            if start:
                filter_c[i, k] = tilt[k]
                filter_c_dot[i, k] = 0.0
            c, c_dot = filter_c[i, k], filter_c_dot[i, k]
            c_ddot = w * w * (tilt[k] - c) - 2.0 * w * c_dot
            att_ref[k], att_ref_dot[k], att_ref_ddot[k] = c, c_dot, c_ddot
            filter_c_dot[i, k] = c_dot + dt * c_ddot
            filter_c[i, k] = c + dt * filter_c_dot[i, k]
        att_ref[2], att_ref_dot[2], att_ref_ddot[2] = psi_d, ref[i, 1, 3], ref[i, 2, 3]
        for j in range(3):
            attitude_command[i, j] = att_ref[j]

        # 4. attitude loop
        p, q, r = y[i, 9], y[i, 10], y[i, 11]
        gyro = ((iy - iz) / ix * q * r, (iz - ix) / iy * p * r, (ix - iy) / iz * p * q)
        inertia = (ix, iy, iz)
        for j in range(3):
            e = y[i, 3 + j] - att_ref[j]
            if j == 2:
                e = wrap_angle(e)
            e_dot = y[i, 9 + j] - att_ref_dot[j]
            if start:
                attitude_state[i, j] = law_start(law, e, attitude_gains)
            alpha, rate = law_command(law, e, e_dot, att_ref_ddot[j], d_hat[3 + j], attitude_state[i, j], t[i],
                                      attitude_gains)
            attitude_state[i, j] = law_advance(law, attitude_state[i, j], rate, False, dt)
            torque[j] = inertia[j] * (alpha - gyro[j])

        # 5. mixer with attitude priority (allocate_thrusts: inputs_to_thrusts of [0, U2, U3, U4])
        arm, drag = params[ARM], params[DRAG]
        tu2, tu3, tu4 = torque[0] / (2.0 * arm), torque[1] / (2.0 * arm), torque[2] / (4.0 * drag)
        f_tau[0] = 0.0 - tu3 + tu4
        f_tau[1] = 0.0 - tu2 - tu4
        f_tau[2] = 0.0 + tu3 + tu4
        f_tau[3] = 0.0 + tu2 - tu4
        low, high = f_tau[0], f_tau[0]
        for k in range(1, 4):
            low, high = minimum(low, f_tau[k]), maximum(high, f_tau[k])
        lower = params[THRUST_MIN] - low
        upper = params[THRUST_MAX] - high
        quarter = thrust / 4.0
        if lower <= upper:
            quarter = minimum(maximum(quarter, lower), maximum(lower, upper))
        else:
            quarter = 0.5 * (lower + upper)
        for k in range(4):
            out[i, k] = quarter + f_tau[k]
