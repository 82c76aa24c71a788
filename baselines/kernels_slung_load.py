"""Paper 004's expert and its energy-law rivals, ``act`` written once:
:meth:`baselines.slung_load.EnergyAntiSwing.act` (and so :class:`~baselines.slung_load.CFOAntiSwing`,
``ESOAntiSwing``, ``NFAntiSwing``, ``WAAntiSwing``, ``WDOAntiSwing``) runs :func:`energy_anti_swing_act`, compiled
with numba or, with kernels off (:func:`uavgym.kernels.enabled`) or ``use_kernel = False``, as this Python source.

One copy at a time: the observer (the CFO or the linear ESO of :mod:`baselines.observers`: propagate over the last
period, start, observe), the force-level estimate d_hat = R(n)[:3] z3_hat, the energy function and the law (49)
(the equations: the docstrings of :mod:`baselines.slung_load` and of the observer classes). The nominal model's
rate is :func:`uavgym.kernels.slung_load.derivatives`, the plant's compiled closed form with d = 0.
``tests/test_expert_kernels.py`` checks the kernel against the numpy writing (the observer classes'
``propagate``/``start``/``observe`` and the law in numpy) to 1e-12.
"""

from __future__ import annotations

import numpy as np

from baselines import slung_load
from uavgym.kernels import libm, njit
from uavgym.kernels.slung_load import derivatives

OBSERVERS = {None: 0, "cfo": 1, "eso": 2}
"""The observers the kernel knows: none (d_hat = 0), the CFO and the ESO."""
NO_OBSERVER, CFO, ESO = OBSERVERS[None], OBSERVERS["cfo"], OBSERVERS["eso"]

sig = njit(slung_load.sig)
"""The regularised signed power of the law (49): :func:`baselines.slung_load.sig`, compiled."""

# layout of the ``params`` vector (see EnergyAntiSwing._kernel_args)
(QUAD_MASS, LOAD_MASS, CABLE, GRAVITY, R, RV, KP, KD, KS, KSV, SQ, SL, EPSILON, ETA1, ETA2, DT) = range(16)
NUM_PARAMS = 16

# The observer's state is six (N, 5) arrays, (z1_hat, z2_hat, z0, z3_hat, e1, e2): the observer
# object's ``z1_hat``, ``z2_hat``, ``z0`` (the CFO's), ``estimate`` and the innovations at the last
# measurement ``_e1`` (z1 - z1_hat) and ``_e2`` (the CFO's z2 - z2_hat); what an observer lacks is a spare array.


@njit
def propagate(i, kind, z1h, z2h, z0, z3h, e1h, e2h, G, previous, u, params, xs, rate):
    """Observer of copy ``i`` over the last period from the measurement ``previous[i]`` under ``u[i]``
    (:meth:`~baselines.observers.CompensationFunctionObserver.propagate`,
    :meth:`~baselines.observers.ExtendedStateObserver.propagate`); ``xs`` (10,), ``rate`` (10,) scratch."""
    dt = params[DT]
    for c in range(10):
        xs[c] = previous[i, c]
    if kind == ESO:  # the ESO's model uses z2_hat
        for c in range(5):
            xs[5 + c] = z2h[i, c]
    derivatives(xs, u[i, 0], u[i, 1], u[i, 2], params[QUAD_MASS], params[LOAD_MASS], params[CABLE],
                params[GRAVITY], rate)
    for c in range(5):
        z2_hat = z2h[i, c]
        if kind == CFO:
            z1h[i, c] = z1h[i, c] + dt * z2_hat
            z2h[i, c] = z2_hat + dt * (rate[5 + c] + z3h[i, c])
            z0[i, c] = z0[i, c] + dt * (params[ETA1] * G[0, c] * e1h[i, c] + params[ETA2] * G[1, c] * e2h[i, c])
        else:
            e1 = e1h[i, c]
            z1h[i, c] = z1h[i, c] + dt * (z2_hat + G[0, c] * e1)
            z2h[i, c] = z2_hat + dt * ((rate[5 + c] + z3h[i, c]) + G[1, c] * e1)
            z3h[i, c] = z3h[i, c] + dt * G[2, c] * e1


@njit
def observe(i, kind, zero_start, start, z1h, z2h, z0, z3h, e1h, e2h, G, y):
    """Start copy ``i``'s observer when ``start`` (at the measurement, or at zero with ``zero_start``), then
    record the innovations at the measurement ``y[i]`` and (the CFO) update z3_hat
    (:meth:`~baselines.observers.CompensationFunctionObserver.observe`, ``ExtendedStateObserver.observe``)."""
    for c in range(5):
        z1, z2 = y[i, c], y[i, 5 + c]
        if start:
            z1h[i, c] = 0.0 if zero_start else z1
            z2h[i, c] = 0.0 if zero_start else z2
            if kind == CFO:
                z0[i, c] = 0.0
            else:
                z3h[i, c] = 0.0
        e1h[i, c] = z1 - z1h[i, c]
        if kind == CFO:
            e2h[i, c] = z2 - z2h[i, c]
            z3h[i, c] = (z0[i, c] + G[0, c] * e1h[i, c]) + G[1, c] * e2h[i, c]


@njit
def energy_anti_swing_act(y, ref, last_input, first, fresh, params, kind, zero_start, G, z1h, z2h, z0, z3h, e1h,
                          e2h, previous, d_hat, energy, u):
    """One ``act`` of every copy: observer, d_hat, energy function and the law (49).

    :param y: measurements (N, 10): p_Q, alpha, beta, V_Q, alpha', beta'
    :param ref: reference (N, 3, 3): p_Qd and its two derivatives
    :param last_input: force applied over the last period (N, 3)
    :param first: copies whose episode starts now (N,) bool
    :param fresh: copies reset since the last call (N,) bool; cleared here
    :param params: masses, gains and control period, laid out as the ``QUAD_MASS ... DT`` indices
    :param kind: :data:`NO_OBSERVER`, :data:`CFO` or :data:`ESO`
    :param zero_start: observer states start at zero instead of the measurement
    :param G: observer gains (3, 5): the CFO's N1, N2 (row 2 unused) or the ESO's Ns1, Ns2, Ns3
    :param z1h, z2h, z0, z3h, e1h, e2h: the observer's state (N, 5) each (see above); updated in place
    :param previous: the last measurement (N, 10), replaced by ``y``
    :param d_hat: the force-level estimate (N, 3), written (left as it is without an observer)
    :param energy: E = S_Q f_Q + S_L E_L (N,), written
    :param u: (N, 3) output, U1 before saturation
    """
    M, m, l, g = params[QUAD_MASS], params[LOAD_MASS], params[CABLE], params[GRAVITY]
    total = M + m
    eps = params[EPSILON]
    xs, rate = np.empty(10), np.empty(10)
    for i in range(y.shape[0]):
        start = fresh[i] or first[i]
        fresh[i] = False
        a, b, ad, bd = y[i, 3], y[i, 4], y[i, 8], y[i, 9]
        sa, ca, sb, cb = libm.sin(a), libm.cos(a), libm.sin(b), libm.cos(b)
        if kind != NO_OBSERVER:
            if not start:
                propagate(i, kind, z1h, z2h, z0, z3h, e1h, e2h, G, previous, last_input, params, xs, rate)
            observe(i, kind, zero_start, start, z1h, z2h, z0, z3h, e1h, e2h, G, y)
            # the first three rows of R(n) (uavgym.plants.slung_load.lagrange_form) times z3_hat, left to right
            ml = m * l
            z = (z3h[i, 0], z3h[i, 1], z3h[i, 2], z3h[i, 3], z3h[i, 4])
            d_hat[i, 0] = (((total * z[0] + 0.0 * z[1]) + 0.0 * z[2]) + ml * ca * cb * z[3]) + -ml * sa * sb * z[4]
            d_hat[i, 1] = (((0.0 * z[0] + total * z[1]) + 0.0 * z[2]) + 0.0 * z[3]) + ml * cb * z[4]
            d_hat[i, 2] = (((0.0 * z[0] + 0.0 * z[1]) + total * z[2]) + ml * sa * cb * z[3]) + ml * ca * sb * z[4]
        for c in range(10):
            previous[i, c] = y[i, c]
        rho = (l * (sa * cb + 0.0), l * (sb + 0.0), l * (-ca * cb + 1.0))
        rho_dot = (l * (ca * cb * ad + -sa * sb * bd), l * (0.0 * ad + cb * bd), l * (sa * cb * ad + ca * sb * bd))
        kinetic_q = 0.0
        kinetic_l = 0.0
        for j in range(3):
            e1 = y[i, j] - ref[i, 0, j]
            ev = y[i, 5 + j] - ref[i, 1, j]
            vl_err = ev + rho_dot[j]  # (45): V_L - V_Ld with V_Ld = V_Qd
            kinetic_q = kinetic_q + ev**2
            kinetic_l = kinetic_l + vl_err**2
            hover = total * g if j == 2 else total * g * 0.0
            u[i, j] = (((((hover + total * ref[i, 2, j]) - d_hat[i, j]) - params[KP] * sig(e1, params[R], eps))
                        - params[KD] * sig(ev, params[RV], eps)) + params[KS] * rho[j]) + params[KSV] * rho_dot[j]
        potential = m * g * l * (1.0 - ca * cb)
        energy[i] = params[SQ] * 0.5 * M * kinetic_q + params[SL] * (0.5 * m * kinetic_l + potential)
