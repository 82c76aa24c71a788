"""Finite-time command filter (Levant differentiator), with optional saturation of its input and output."""

from __future__ import annotations

import numpy as np

from uavgym.effects.saturation import saturate


def signed_power(x: np.ndarray, power: float) -> np.ndarray:
    """[x]^a = |x|^a sign(x), elementwise (the paper's notation for fractional powers)."""
    return np.sign(x) * np.abs(x) ** power


class FiniteTimeCommandFilter:
    """Finite-time command filter of paper 000 in Levant's robust-differentiator form.

        x1_dot = -rho1 |x1 - sat(alpha_d)|^(1/2) sign(x1 - sat(alpha_d)) + x2
        x2_dot = -rho2 sign(x2 - x1_dot)
        alpha = sat(x1),  alpha_dot = x1_dot (0 where the output saturation is active)

    Levant, "Robust exact differentiation via sliding mode technique", Automatica 34(3), 1998, eq. 7;
    used as the finite-time command filter by Yu, Shi, Zhao, Automatica 92 (2018) (paper 000, Lemmas 3-5).

    Our reading (a reconstruction; docs/MODELS.md, paper 000): the paper's filter feeds forward
    ``d/dt sat(alpha_d)``, the very derivative the filter exists to provide; Levant's form needs no such
    term, and its output rate ``x1_dot`` is the derivative estimate. ``rho1 = 5.2404``, ``rho2 = 2.1163``
    are the paper's varrho_{i,1}, varrho_{i,2}. ``limit = None`` gives the plain filter of the comparison
    method; a number gives the paper's filter with virtual-control-law saturation at ``+-limit``.
    Discretised with forward Euler at the control period; each copy starts with ``x1`` on its first input.

    :param rho1: gain of the square-root term
    :param rho2: gain of the sign term (bounds the tracked input's second derivative)
    :param limit: saturation level of the virtual control (input and output), or None
    :param shape: (N, m) state shape
    """

    def __init__(self, rho1: float, rho2: float, limit: float | None, shape: tuple[int, int]) -> None:
        self.rho1, self.rho2, self.limit = rho1, rho2, limit
        self.x1 = np.zeros(shape)
        self.x2 = np.zeros(shape)

    def _sat(self, v: np.ndarray) -> np.ndarray:
        return v if self.limit is None else saturate(v, self.limit)

    def start(self, rows: np.ndarray, command: np.ndarray) -> None:
        """Initialise copies ``rows`` (bool mask) on their current input, at rest."""
        self.x1[rows] = self._sat(command)[rows]
        self.x2[rows] = 0.0

    def step(self, dt: float, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Filter output ``alpha`` and its rate ``alpha_dot`` now, then advance the state by ``dt``."""
        target = self._sat(command)
        x1_dot = -self.rho1 * signed_power(self.x1 - target, 0.5) + self.x2
        x2_dot = -self.rho2 * np.sign(self.x2 - x1_dot)
        alpha = self._sat(self.x1)
        alpha_dot = x1_dot if self.limit is None else np.where(np.abs(self.x1) < self.limit, x1_dot, 0.0)
        self.x1 = self.x1 + dt * x1_dot
        self.x2 = self.x2 + dt * x2_dot
        return alpha, alpha_dot


class FirstOrderCommandFilter:
    """First-order command filter of command-filtered backstepping (Farrell, Polycarpou, Sharma, Dong,
    IEEE TAC 54(6), 2009; paper 001's "epsilon_alpha alpha_dot + alpha = alpha_d, alpha(0) = alpha_d(0)"):

        alpha_dot = (alpha_d - alpha) / epsilon_alpha

    ``alpha_dot`` is the derivative the next backstepping step feeds forward. Discretised exactly at the
    control period with alpha_d held over it: alpha_{k+1} = alpha_d + (alpha_k - alpha_d) e^{-dt/epsilon}.
    Each copy starts on its first command (alpha = alpha_d, alpha_dot = 0).

    :param time_constant: epsilon_alpha (s), > 0
    :param shape: (N, m) state shape
    """

    def __init__(self, time_constant: float, shape: tuple[int, int]) -> None:
        if not (np.isfinite(time_constant) and time_constant > 0):
            raise ValueError(f"time_constant must be > 0 s, got {time_constant!r}")
        self.time_constant = float(time_constant)
        self.alpha = np.zeros(shape)

    def start(self, rows: np.ndarray, command: np.ndarray) -> None:
        """Initialise copies ``rows`` (bool mask) on their current command."""
        self.alpha[rows] = command[rows]

    def step(self, dt: float, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Output ``alpha`` and its rate ``alpha_dot`` now, then advance the state by ``dt``
        (:func:`first_order_step`)."""
        alpha, alpha_dot, self.alpha = first_order_step(self.alpha.copy(), command, self.time_constant,
                                                        np.exp(-dt / self.time_constant))
        return alpha, alpha_dot


def first_order_step(alpha, command, time_constant, decay):
    """One period of :class:`FirstOrderCommandFilter`: (alpha, alpha_dot, alpha at the next period) with
    alpha_dot = (alpha_d - alpha) / epsilon_alpha and alpha_{k+1} = alpha_d + (alpha_k - alpha_d) decay,
    decay = e^{-dt/epsilon_alpha}. Elementwise (floats or equal-shaped arrays): the filter's one source, run
    by numpy on batches and compiled per copy by :mod:`baselines.kernels_fixed_wing_attitude`."""
    return alpha, (command - alpha) / time_constant, command + (alpha - command) * decay
