"""Fixed-step integration of batch-first plant dynamics.

Every plant in uavgym is written as ``derivatives(x, u, w, params) -> x_dot`` with ``x`` of shape
``(N, n)``. The env holds the input ``u`` constant over one control period (zero-order hold, as a digital
controller does) and advances the state with ``substeps`` classical Runge-Kutta 4 steps inside it.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

Dynamics = Callable[[np.ndarray, float], np.ndarray]
"""``f(x, tau) -> x_dot`` for the state ``x`` (N, n) at time offset ``tau`` (s) inside the control period."""


def rk4_step(f: Dynamics, x: np.ndarray, h: float, tau: float = 0.0) -> np.ndarray:
    """One classical RK4 step of length ``h`` (s) from ``x`` at time offset ``tau`` (s).

    x_{k+1} = x_k + h/6 (k1 + 2 k2 + 2 k3 + k4), local error O(h^5) (Butcher, *Numerical Methods for
    Ordinary Differential Equations*, 2016, Sec. 32).
    """
    k1 = f(x, tau)
    k2 = f(x + 0.5 * h * k1, tau + 0.5 * h)
    k3 = f(x + 0.5 * h * k2, tau + 0.5 * h)
    k4 = f(x + h * k3, tau + h)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def integrate_zoh(f: Dynamics, x: np.ndarray, period: float, substeps: int) -> np.ndarray:
    """Advance ``x`` over one control period (s) with ``substeps`` RK4 steps; the caller holds u fixed in ``f``."""
    if substeps < 1:
        raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
    h = period / substeps
    for i in range(substeps):
        x = rk4_step(f, x, h, i * h)
    return x


def substeps_for(control_period: float, physics_step: float) -> int:
    """Number of physics steps per control period; a clear error when the period is not a whole multiple.

    :param control_period: controller sample time (s), > 0
    :param physics_step: integrator step (s), > 0 and dividing ``control_period``
    """
    if not (np.isfinite(control_period) and control_period > 0):
        raise ValueError(f"control period must be a positive number of seconds, got {control_period!r}")
    if not (np.isfinite(physics_step) and physics_step > 0):
        raise ValueError(f"physics step must be a positive number of seconds, got {physics_step!r}")
    ratio = control_period / physics_step
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ValueError(
            f"control period {control_period!r} s is not a whole multiple of the physics step "
            f"{physics_step!r} s (ratio {ratio:.6g}); choose a physics step that divides it"
        )
    return n
