"""Disturbance observers shared by the experts."""

from __future__ import annotations

import numpy as np


class MomentumDisturbanceObserver:
    """PI momentum observer: the dimensionally consistent form of paper 000's "improved disturbance observer".

    For a plant ``J omega_dot = f(omega) + u + d`` with generalised momentum ``h = J omega``:

        h_hat_dot = f(omega) + u + d_hat
        d_hat     = eps1 (h - h_hat) + eps2 * integral_0^t (h - h_hat) ds

    With ``s`` the integral of the innovation this gives ``s'' + eps1 s' + eps2 s = d``, so
    ``d_hat / d = (eps1 s + eps2) / (s^2 + eps1 s + eps2)``: unit DC gain, a second-order low-pass.

    What we changed from the paper (Sec. "Improved Disturbance Observer Design"): the paper's observer adds
    the auxiliary state ``a`` (whose rate is an angular acceleration plus a torque) to ``J^-1`` times torques
    and subtracts ``J omega`` from ``a``: the units do not match. We keep its idea, an auxiliary state driven
    by the model and the estimate, an innovation built from ``J omega``, and a proportional-plus-integral
    estimate with the paper's eps1 = 10, eps2 = 5, in momentum units (RECOVERED.md 5.3). Discretised with
    forward Euler at the control period, using the input actually applied over the last period.

    :param eps1: proportional gain (1/s)
    :param eps2: integral gain (1/s^2)
    :param shape: (N, m) state shape
    """

    def __init__(self, eps1: float, eps2: float, shape: tuple[int, int]) -> None:
        self.eps1, self.eps2 = eps1, eps2
        self.h_hat = np.zeros(shape)
        self.integral = np.zeros(shape)
        self.estimate = np.zeros(shape)
        self._innovation = np.zeros(shape)
        self._rate = np.zeros(shape)

    def start(self, rows: np.ndarray, momentum: np.ndarray) -> None:
        """Initialise copies ``rows`` (bool mask) at the measured momentum, with a zero estimate."""
        self.h_hat[rows] = momentum[rows]
        self.integral[rows] = 0.0
        self.estimate[rows] = 0.0
        self._innovation[rows] = 0.0
        self._rate[rows] = 0.0

    def update(self, dt: float, momentum: np.ndarray, model_rate: np.ndarray, last_input: np.ndarray,
               running: np.ndarray) -> np.ndarray:
        """Propagate over the last period (copies in ``running``), then return d_hat at the new measurement.

        :param momentum: measured J omega now (N, m)
        :param model_rate: f(omega) now (N, m), used for the next propagation
        :param last_input: input applied over the last period (N, m)
        :param running: copies that were already running at the previous step (N,)
        """
        if running.all():  # the usual case: no masked indexing
            self.h_hat += dt * (self._rate + last_input + self.estimate)
            self.integral += dt * self._innovation
        else:
            r = running
            self.h_hat[r] += dt * (self._rate[r] + last_input[r] + self.estimate[r])
            self.integral[r] += dt * self._innovation[r]
        innovation = momentum - self.h_hat
        self.estimate = self.eps1 * innovation + self.eps2 * self.integral
        self._innovation = innovation
        self._rate = model_rate
        return self.estimate
