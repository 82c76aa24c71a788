"""Paper 001's expert's ``act``, written once: :meth:`baselines.fixed_wing_attitude.ObserverBackstepping.act` runs
:func:`observer_backstepping_act`, compiled with numba or, with kernels off (:func:`uavgym.kernels.enabled`) or
``use_kernel = False``, as this Python source (:func:`uavgym.kernels.python_of`).

One copy at a time, in one loop: the propagation of every observer and of the auxiliary system over the last
period, the restart of the copies that start now, the estimates at the new measurement, the virtual law, the
first-order command filter (:func:`baselines.command_filter.first_order_step`, the filter's one source) and the
control law (the equations: the class docstring of :class:`~baselines.fixed_wing_attitude.ObserverBackstepping`). The
nominal model is not written here: the elementwise ``*_terms`` functions of :mod:`uavgym.plants.fixed_wing_attitude_model`
are compiled for one copy as they stand. ``tests/test_expert_kernels.py`` checks the kernel over whole rollouts
against a numpy writing of the same equations (to 1e-12: numpy's SIMD ``exp``, ``tanh`` and trigonometric
functions against the C library's, ``np.linalg.solve``'s pivoted LU against the closed form below, and
``einsum``/``sum`` orders against left-to-right sums).
"""

from __future__ import annotations

import numpy as np

from baselines.command_filter import first_order_step
from uavgym.kernels import libm, njit
from uavgym.kernels.scalar import sign
from uavgym.plants import fixed_wing_attitude_model as model

_g1_terms = njit(model.g1_terms)
_f1_terms = njit(model.f1_terms)
_aero_moment_terms = njit(model.aero_moment_terms)
_f2_terms = njit(model.f2_terms)
_first_order_step = njit(first_order_step)

# layout of the ``params`` vector (see ObserverBackstepping._kernel_args)
(RHO, C1, C2, KAPPA, IOTA, GAMMA, TAU1, TAU2, KE1, KE2, EPS_ALPHA, EPS, FAULT_LEAK, DELTA_GAIN, DELTA_LEAK,
 RBF_LEAK, RBF_WIDTH, AIRSPEED, DENSITY, THRUST, DT, DECAY) = range(22)
NUM_PARAMS = 22

# rows of the per-copy state ``S`` (N, NUM_STATE, 3): the observers, the auxiliary system, the robust gain,
# the last command, the RBF outputs at the last measurement, the filter, and that measurement (y1, y2, gate)
(CHI1, CHI2, FAULT, ETA1, ETA2, D1, D2, XI1, XI2, DELTA, TAU, NN1, NN2, ALPHA, Y1, Y2, GATE) = range(17)
NUM_STATE = 17
WORK_ROWS = 6
"""Rows of the kernel's per-copy scratch (3 in :func:`propagate`, 6 at the measurement)."""


@njit
def innovation(y1, s_hat, chi1_hat, gate):
    """e_o1 of one channel: r = y1 - s_hat - chi1_hat inside the output limits (gate 1), and
    max(sign(y1) r, 0) sign(y1) on a clipped channel (gate 0): ObserverBackstepping's class docstring."""
    r = (y1 - s_hat) - chi1_hat
    side = sign(y1)
    outward = side * r
    if outward <= 0.0:  # np.maximum(outward, 0): a NaN stays NaN
        outward = 0.0
    return gate * r + (1.0 - gate) * outward * side


@njit
def g1_matrix(alpha, beta):
    """g1(chi1) as a tuple of its 9 entries, row by row (:func:`uavgym.plants.fixed_wing_attitude_model.g1_terms`)."""
    g00, g02, g10, g12, g20, g22 = _g1_terms(alpha, beta)
    return g00, 1.0, g02, g10, 0.0, g12, g20, 0.0, g22


@njit
def mat_vec(m, v0, v1, v2):
    """M v for M a tuple of 9 entries, row by row, each row summed left to right."""
    return (
        (m[0] * v0 + m[1] * v1) + m[2] * v2,
        (m[3] * v0 + m[4] * v1) + m[5] * v2,
        (m[6] * v0 + m[7] * v1) + m[8] * v2,
    )


@njit
def mat_t_vec(m, v0, v1, v2):
    """M^T v for M a tuple of 9 entries, row by row."""
    return (
        (m[0] * v0 + m[3] * v1) + m[6] * v2,
        (m[1] * v0 + m[4] * v1) + m[7] * v2,
        (m[2] * v0 + m[5] * v1) + m[8] * v2,
    )


@njit
def g1_solve(m, b0, b1, b2):
    """x with g1 x = b, g1 = [[g00, 1, g02], [g10, 0, g12], [g20, 0, g22]] (``m`` as :func:`g1_matrix`): rows 1
    and 2 do not involve x1, so (x0, x2) is Cramer's rule on them, det = g10 g22 - g12 g20 = 1 / cos(beta), and
    x1 = b0 - g00 x0 - g02 x2."""
    det = m[3] * m[8] - m[5] * m[6]
    x0 = (m[8] * b1 - m[5] * b2) / det
    x2 = (m[3] * b2 - m[6] * b1) / det
    return x0, (b0 - m[0] * x0) - m[2] * x2, x2


@njit
def f1_of(a, b, mu, params, P):
    """The nominal f1 (3 values, rad/s) at the model's operating point, gamma = 0."""
    return _f1_terms(a, b, mu, params[AIRSPEED], params[DENSITY], params[THRUST], 0.0, P)


@njit
def f2_of(a, b, p, q, r, params, P, C):
    """The nominal f2 (3 values, rad/s^2) at the model's airspeed and density."""
    La, Ma, Na = _aero_moment_terms(a, b, p, q, r, params[AIRSPEED], params[DENSITY], P)
    return _f2_terms(p, q, r, La, Ma, Na, C)


@njit
def rbf_basis(z1, z2, centres, width, phi, j):
    """phi_k = exp(-||(z1, z2) - c_k||^2 / b^2) over the centres (K, 2), into row ``j`` of ``phi`` (3, K)."""
    for k in range(centres.shape[0]):
        d = (z1 - centres[k, 0]) ** 2 + (z2 - centres[k, 1]) ** 2
        phi[j, k] = libm.exp(-d / width**2)


@njit
def rbf_output(weights, i, net, j, phi):
    """psi_hat^T phi of channel ``j`` (row ``j`` of ``phi``) of network ``net`` of copy ``i``."""
    total = 0.0
    for k in range(phi.shape[1]):
        total = total + weights[i, net, j, k] * phi[j, k]
    return total


@njit
def propagate(i, u, S, weights, params, P, C, g2, centres, auxiliary, phi, work):
    """Copy ``i`` over the last period: every observer, the auxiliary system (with ``auxiliary``) and the RBF
    weights by forward Euler from the state at the last measurement (``S[i]``) with the input ``u[i]``
    applied since; ``g2`` as :func:`mat_vec` takes it; ``phi`` (3, K) and ``work`` (WORK_ROWS, 3) scratch."""
    dt, rho, iota, kappa = params[DT], params[RHO], params[IOTA], params[KAPPA]
    eo1, eo2, x1 = work[0], work[1], work[2]
    for j in range(3):
        eo1[j] = innovation(S[i, Y1, j], S[i, FAULT, j], S[i, CHI1, j], S[i, GATE, j])
        eo2[j] = S[i, Y2, j] - S[i, CHI2, j]
        x1[j] = S[i, CHI1, j] + eo1[j]
        rbf_basis(S[i, CHI1, j], S[i, CHI2, j], centres, params[RBF_WIDTH], phi, j)
    c1 = (S[i, CHI1, 0], S[i, CHI1, 1], S[i, CHI1, 2])
    c2 = (S[i, CHI2, 0], S[i, CHI2, 1], S[i, CHI2, 2])
    y2 = (S[i, Y2, 0], S[i, Y2, 1], S[i, Y2, 2])
    G1 = g1_matrix(c1[0], c1[1])
    G1x = g1_matrix(x1[0], x1[1])
    f1c = f1_of(c1[0], c1[1], c1[2], params, P)
    f2c = f2_of(c1[0], c1[1], c2[0], c2[1], c2[2], params, P, C)
    f1x = f1_of(x1[0], x1[1], x1[2], params, P)
    f2x = f2_of(x1[0], x1[1], y2[0], y2[1], y2[2], params, P, C)
    G1c2 = mat_vec(G1, c2[0], c2[1], c2[2])
    G1xy2 = mat_vec(G1x, y2[0], y2[1], y2[2])
    g2u = mat_vec(g2, u[i, 0], u[i, 1], u[i, 2])
    G1xi2 = mat_vec(G1, S[i, XI2, 0], S[i, XI2, 1], S[i, XI2, 2])
    g2du = mat_vec(g2, u[i, 0] - S[i, TAU, 0], u[i, 1] - S[i, TAU, 1], u[i, 2] - S[i, TAU, 2])
    step = params[DT] * params[GAMMA]
    leak = params[RBF_LEAK]
    for j in range(3):
        nn1 = rbf_output(weights, i, 0, j, phi)
        nn2 = rbf_output(weights, i, 1, j, phi)
        chi1_dot = ((((rho * c1[j] + f1c[j]) + nn1) + S[i, D1, j]) + G1c2[j]) + params[C1] * eo1[j]
        chi2_dot = ((((rho * c2[j] + f2c[j]) + nn2) + S[i, D2, j]) + g2u[j]) + params[C2] * eo2[j]
        s = S[i, FAULT, j]
        s_dot = kappa * S[i, GATE, j] * ((S[i, Y1, j] - s) - c1[j]) - s / params[FAULT_LEAK]
        model1 = ((rho * x1[j] + f1x[j]) + nn1) + G1xy2[j]
        model2 = ((rho * y2[j] + f2x[j]) + nn2) + g2u[j]
        eta1_dot = -iota * S[i, ETA1, j] - iota * (iota * x1[j] + model1)
        eta2_dot = -iota * S[i, ETA2, j] - iota * (iota * y2[j] + model2)
        S[i, CHI1, j] = c1[j] + dt * chi1_dot
        S[i, CHI2, j] = c2[j] + dt * chi2_dot
        S[i, FAULT, j] = s + dt * s_dot
        S[i, ETA1, j] = S[i, ETA1, j] + dt * eta1_dot
        S[i, ETA2, j] = S[i, ETA2, j] + dt * eta2_dot
        if auxiliary:
            xi1_dot = -params[TAU1] * S[i, XI1, j] + G1xi2[j]
            xi2_dot = -params[TAU2] * S[i, XI2, j] + g2du[j]
            S[i, XI1, j] = S[i, XI1, j] + dt * xi1_dot
            S[i, XI2, j] = S[i, XI2, j] + dt * xi2_dot
        for k in range(phi.shape[1]):
            w1, w2 = weights[i, 0, j, k], weights[i, 1, j, k]
            weights[i, 0, j, k] = w1 + step * (phi[j, k] * eo1[j] - leak * w1)
            weights[i, 1, j, k] = w2 + step * (phi[j, k] * eo2[j] - leak * w2)


@njit
def observer_backstepping_act(
    y, ref, last_input, first, fresh, params, P, C, g2, g2_inv, out_limit, has_limit, centres, auxiliary,
    S, weights, phi, tau,
):
    """One ``act`` of every copy: propagate (running copies) or restart (copies that start now), then the
    estimates, the virtual law, the command filter and the control law at the new measurement.

    :param y: measurements (N, 6): sat1(chi1 + s), body rates
    :param ref: reference (N, 3, 3): chi1d, its first and second derivative
    :param last_input: moment applied over the last period (N, 3)
    :param first: copies whose episode starts now (N,) bool
    :param fresh: copies reset since the last call (N,) bool; cleared here
    :param params: gains, operating point and control period, laid out as the ``RHO ... DECAY`` indices
    :param P, C: :func:`uavgym.plants.fixed_wing_attitude.aero_constants` and
        :func:`uavgym.plants.fixed_wing_attitude_model.inertia_constants` of the nominal airframe
    :param g2, g2_inv: g2 and its inverse (3, 3)
    :param out_limit: u_bar_1 (3,), read only with ``has_limit``
    :param centres: the RBF centres (K, 2)
    :param auxiliary: run the auxiliary anti-saturation system
    :param S: the per-copy state (N, NUM_STATE, 3), laid out as the ``CHI1 ... GATE`` rows; updated in place
    :param weights: the RBF weights (N, 2, 3, K), updated in place
    :param phi: scratch (3, K)
    :param tau: (N, 3) output, the moment command
    """
    G2 = (g2[0, 0], g2[0, 1], g2[0, 2], g2[1, 0], g2[1, 1], g2[1, 2], g2[2, 0], g2[2, 1], g2[2, 2])
    G2i = (g2_inv[0, 0], g2_inv[0, 1], g2_inv[0, 2], g2_inv[1, 0], g2_inv[1, 1], g2_inv[1, 2],
           g2_inv[2, 0], g2_inv[2, 1], g2_inv[2, 2])
    rho, iota = params[RHO], params[IOTA]
    dt = params[DT]
    work = np.empty((WORK_ROWS, 3))
    for i in range(y.shape[0]):
        start = fresh[i] or first[i]
        fresh[i] = False
        if not start:
            propagate(i, last_input, S, weights, params, P, C, G2, centres, auxiliary, phi, work)
        for j in range(3):
            y1, y2 = y[i, j], y[i, 3 + j]
            if start:
                S[i, CHI1, j], S[i, CHI2, j], S[i, FAULT, j] = y1, y2, 0.0
                S[i, ETA1, j] = -iota * y1  # d1_hat = 0
                S[i, ETA2, j] = -iota * y2  # d2_hat = 0
                S[i, XI1, j] = S[i, XI2, j] = S[i, DELTA, j] = 0.0
                for k in range(phi.shape[1]):
                    weights[i, 0, j, k] = weights[i, 1, j, k] = 0.0
            S[i, Y1, j], S[i, Y2, j] = y1, y2
            S[i, GATE, j] = 1.0 if not has_limit or abs(y1) < out_limit[j] * (1.0 - 1e-9) else 0.0
        c1 = (S[i, CHI1, 0], S[i, CHI1, 1], S[i, CHI1, 2])
        c2 = (S[i, CHI2, 0], S[i, CHI2, 1], S[i, CHI2, 2])
        f1c = f1_of(c1[0], c1[1], c1[2], params, P)
        f2c = f2_of(c1[0], c1[1], c2[0], c2[1], c2[2], params, P, C)
        G1 = g1_matrix(c1[0], c1[1])
        eo1, eo2, e1, F2, rhs, v = work[0], work[1], work[2], work[3], work[4], work[5]
        for j in range(3):
            eo1[j] = innovation(S[i, Y1, j], S[i, FAULT, j], c1[j], S[i, GATE, j])
            eo2[j] = S[i, Y2, j] - c2[j]
            S[i, D1, j] = S[i, ETA1, j] + iota * (c1[j] + eo1[j])
            S[i, D2, j] = S[i, ETA2, j] + iota * S[i, Y2, j]
            rbf_basis(c1[j], c2[j], centres, params[RBF_WIDTH], phi, j)
            S[i, NN1, j] = rbf_output(weights, i, 0, j, phi)
            S[i, NN2, j] = rbf_output(weights, i, 1, j, phi)
            F1 = ((rho * c1[j] + f1c[j]) + S[i, NN1, j]) + S[i, D1, j]
            F2[j] = ((rho * c2[j] + f2c[j]) + S[i, NN2, j]) + S[i, D2, j]
            e1[j] = (c1[j] - ref[i, 0, j]) - S[i, XI1, j]
            rhs[j] = (((-F1 - params[KE1] * e1[j]) + ref[i, 1, j]) - params[TAU1] * S[i, XI1, j]) - params[C1] * eo1[j]
        alpha_d = g1_solve(G1, rhs[0], rhs[1], rhs[2])
        G1te1 = mat_t_vec(G1, e1[0], e1[1], e1[2])
        for j in range(3):
            if start:
                S[i, ALPHA, j] = alpha_d[j]
            alpha, alpha_dot, S[i, ALPHA, j] = _first_order_step(S[i, ALPHA, j], alpha_d[j], params[EPS_ALPHA],
                                                                 params[DECAY])
            e2 = (c2[j] - alpha) - S[i, XI2, j]
            smooth = libm.tanh(e2 / params[EPS])
            v[j] = (((((-F2[j] - params[KE2] * e2) - G1te1[j]) + alpha_dot) - params[TAU2] * S[i, XI2, j])
                    - params[C2] * eo2[j]) - S[i, DELTA, j] * smooth
            S[i, DELTA, j] = S[i, DELTA, j] + dt * params[DELTA_GAIN] * (e2 * smooth - params[DELTA_LEAK] * S[i, DELTA, j])
        out = mat_vec(G2i, v[0], v[1], v[2])
        for j in range(3):
            tau[i, j] = S[i, TAU, j] = out[j]
