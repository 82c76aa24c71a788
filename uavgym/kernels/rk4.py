"""The one compiled RK4 of the plants' kernels: :func:`make_rk4` builds it around a plant's right-hand side.

Classical Runge-Kutta 4 (Butcher, *Numerical Methods for Ordinary Differential Equations*, 2016, Sec. 32),
``substeps`` steps of h = period / substeps over one control period, with the plant's forcing w(t) (what its
right-hand side takes that depends on time alone: a disturbance, plus the held input) at the stage times::

    k1 = f(x,            w(t))
    k2 = f(x + h/2 k1,   w(t + h/2))
    k3 = f(x + h/2 k2,   w(t + h/2))
    k4 = f(x + h k3,     w(t + h))
    x  <- x + h/6 (((k1 + 2 k2) + 2 k3) + k4)

operation by operation and in this order the arithmetic of the numpy oracle :func:`uavgym.integrators.rk4_step`
(``x + 0.5 * h * k1``, ``(h / 6) * (k1 + 2 k2 + 2 k3 + k4)`` summed left to right), so a kernel and its numpy
model agree to rounding. w is evaluated three times a step, not four (k2 and k3 share the midpoint), and a
step's start reuses the last step's end when the two times are the same number (t0 + k h against
t0 + ((k - 1) h + h)).

numba does not cache a function that takes a compiled function as an argument, so the RK4 is a closure made
once per plant, at the import of the plant's kernel module (``rk4 = make_rk4(derivatives, n, forcing)``),
through :func:`uavgym.kernels.njit`: compiled and cached, or plain Python with kernels off. The state size n
is a constant of the closure (the stage loops unroll). The RK4, the right-hand side and the forcing are
inlined into the plant's kernel (``njit(inline=True)``: a compiled call that takes arrays costs their
reference counts, more than a stage's arithmetic), so each passes its arguments as one tuple (numba does not
inline a call with ``*args``) and the copy index apart: the tuples hold what is the same for every copy (the
batch's arrays, read at the copy's row) and a kernel builds them once per call.
"""

from __future__ import annotations

from typing import Callable

from uavgym.kernels import njit


@njit(inline=True)
def held(t, w, i, args):
    """The forcing of a plant whose inputs are all held over the period: nothing depends on time (``w`` is
    not written; the right-hand side reads the held inputs of copy ``i`` from its own arguments)."""
    return None


def make_rk4(derivatives: Callable, size: int, forcing: Callable = held) -> Callable:
    """The RK4 over one control period of the right-hand side ``derivatives`` with the forcing ``forcing``.

    :param derivatives: ``derivatives(x, w, out, i, rhs_args)``: x_dot (n,) of copy ``i`` in the state ``x``
        (n,) into ``out`` (n,), under the forcing ``w`` (m,) at the stage's time
    :param size: the state's length n
    :param forcing: ``forcing(t, w, i, forcing_args)``: the forcing of copy ``i`` at time ``t`` (s) into
        ``w`` (m,) (default :func:`held`: none)
    :returns: ``rk4(x, i, t0, period, substeps, work, w, forcing_args, rhs_args) -> t_last``: advances the
        state ``x`` (n,) of copy ``i`` in place over ``period`` (s) from the time ``t0`` (s) in ``substeps``
        RK4 steps. ``work`` (5, n) is scratch (nothing is allocated), ``w`` (2, m) holds the forcing (row 0 at
        a step's start and end, row 1 at its midpoint; (2, 0) with :func:`held`). Returns the time of the
        last stage, t0 + ((substeps - 1) h + h), at which ``w[0]`` holds the forcing.
    """

    def rk4(x, i, t0, period, substeps, work, w, forcing_args, rhs_args):
        h = period / substeps
        half = 0.5 * h
        sixth = h / 6.0
        xk, k1, k2, k3, k4 = work[0], work[1], work[2], work[3], work[4]
        w_ends, w_mid = w[0], w[1]
        forcing(t0 + 0.0, w_ends, i, forcing_args)
        for k in range(substeps):
            tau = k * h
            if k > 0 and tau != (k - 1) * h + h:  # this step's start is not the last step's end: evaluate
                forcing(t0 + tau, w_ends, i, forcing_args)
            derivatives(x, w_ends, k1, i, rhs_args)
            forcing(t0 + (tau + 0.5 * h), w_mid, i, forcing_args)
            for c in range(size):
                xk[c] = x[c] + half * k1[c]
            derivatives(xk, w_mid, k2, i, rhs_args)
            for c in range(size):
                xk[c] = x[c] + half * k2[c]
            derivatives(xk, w_mid, k3, i, rhs_args)
            forcing(t0 + (tau + h), w_ends, i, forcing_args)
            for c in range(size):
                xk[c] = x[c] + h * k3[c]
            derivatives(xk, w_ends, k4, i, rhs_args)
            for c in range(size):
                x[c] = x[c] + sixth * (((k1[c] + 2.0 * k2[c]) + 2.0 * k3[c]) + k4[c])
        return t0 + ((substeps - 1) * h + h)

    return njit(rk4, inline=True)
