"""Paper 003's expert for ``uavgym/QuadrotorTrajectory-v0``: non-singular predefined-time backstepping
sliding mode control (NPBSSM) in both loops of the shared dual-loop structure
(:mod:`baselines.quadrotor_trajectory.dual_loop`), with the paper's predefined-time disturbance observer. ``act`` runs compiled
(:mod:`baselines.kernels_quadrotor_trajectory`); the numpy classes here hold the gains and state and are the
tests' oracle."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baselines.command_filter import signed_power
from baselines.quadrotor_trajectory.dual_loop import ChannelLaw, DualLoopController, LoopGains
from uavgym.control import ControlSpec
from uavgym.plants.quadrotor_trajectory import QuadrotorParams, accelerations, thrusts_to_inputs
from uavgym.validation import require_positive


@dataclass(frozen=True)
class ObserverGains:
    """Gains of :class:`PredefinedTimeDisturbanceObserver` (**our choice**, the paper gives none):
    iota = 30 1/s, zeta = 1, eta = 1, beta = 0.05, k_l = k_r = 2, l = 0.5, r = 0.8. The paper asks
    0 < l, r < 1; a reconstruction of the paper proposes iota = 20, zeta = 2, eta = 5, beta = 0.01,
    k_l = k_r = 5 and r = 1.5 for 1 ms steps. At our 5 ms period the slope of the tanh term at 0,
    zeta eta / beta, must stay well below 2 / dt = 400 1/s or the discrete observer chatters (1000 1/s with
    the proposal; 20 1/s here), and k_l = 2 keeps the discrete chattering of sig^0.5 near
    (k_l dt)^2 / 4 ~ 1e-4 m/s. iota = 30 cuts the lag on the 1 rad/s disturbance to ~3 %.)"""

    iota: float = 30.0
    zeta: float = 1.0
    eta: float = 1.0
    beta: float = 0.05
    k_l: float = 2.0
    k_r: float = 2.0
    l: float = 0.5
    r: float = 0.8

    def __post_init__(self) -> None:
        for name in ("iota", "zeta", "eta", "beta", "k_l", "k_r"):
            require_positive(f"observer gain {name}", getattr(self, name))
        if not (0 < self.l < 1 and 0 < self.r < 1):
            raise ValueError(f"observer powers must satisfy 0 < l, r < 1 (paper 003), got l={self.l!r}, r={self.r!r}")


class PredefinedTimeDisturbanceObserver:
    """Disturbance observer of paper 003 in an implementable, reconstructed form (docs/MODELS.md, paper 003):

        sigma = v - xi,   xi_dot = f(x, U) + D_hat,
        D_hat = iota sigma + zeta tanh(eta sigma / (|sigma| + beta)) + k_l sig^l(sigma) + k_r sig^r(sigma)

    per channel, with v = [x_dot, y_dot, z_dot, phi_dot, theta_dot, psi_dot] the measured velocities and
    f(x, U) the nominal model's accelerations (:func:`uavgym.plants.quadrotor_trajectory.accelerations`) under
    the thrusts applied over the last period. The printed observer has sigma on both sides and "+ G u +
    f(Theta)" on the right of sigma_dot; this reading keeps its terms (linear, tanh and two fractional
    powers of the innovation, the model G u + f) with sigma the velocity innovation, so that
    sigma_dot = D - D_hat and every term pushes sigma to zero. Forward Euler at the control period.

    :param gains: :class:`ObserverGains`
    :param shape: (N, 6)
    """

    def __init__(self, gains: ObserverGains, shape: tuple[int, int]) -> None:
        self.gains = gains
        self.xi = np.zeros(shape)
        self.estimate = np.zeros(shape)
        self._previous = np.zeros((shape[0], 12))

    def update(self, dt: float, y: np.ndarray, last_input: np.ndarray, start: np.ndarray,
               model: QuadrotorParams) -> np.ndarray:
        """Propagate xi over the last period (copies not in ``start``), then return D_hat now."""
        g = self.gains
        run = ~start
        if np.any(run):
            U = thrusts_to_inputs(last_input[run], model.arm_length, model.drag_coefficient)
            f = accelerations(self._previous[run], U, model.mass, model.J, model.gravity)
            self.xi[run] += dt * (f + self.estimate[run])
        v = y[:, 6:12]
        self.xi[start] = v[start]
        sigma = v - self.xi
        self.estimate[:] = (g.iota * sigma + g.zeta * np.tanh(g.eta * sigma / (np.abs(sigma) + g.beta))
                            + g.k_l * signed_power(sigma, g.l) + g.k_r * signed_power(sigma, g.r))
        self.estimate[start] = 0.0
        self._previous[:] = y
        return self.estimate


@dataclass(frozen=True)
class NPBSSMGains(LoopGains):
    """Gains of one NPBSSM loop.

    Position loop: k1 = 1, k2 = 1, alpha = 1.5, gamma = 0.6, T_c = 3 s are the paper's; lambda1 = lambda2
    and v1 = v2 are **ours** (the paper asks lambda1 >= 0.5, v1 >= 0). Attitude loop: all **ours** (the
    paper gives none), see :meth:`NPBSSM.default_gains`.
    """

    k1: float = 1.0
    k2: float = 1.0
    alpha: float = 1.5
    gamma: float = 0.6
    Tc: float = 3.0
    lambda1: float = 1.0
    lambda2: float = 1.0
    v1: float = 1e-3
    v2: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("k1", "k2", "Tc", "v1", "v2"):
            require_positive(f"NPBSSM gain {name}", getattr(self, name))
        if not 1 < self.alpha < 2:
            raise ValueError(f"alpha must lie in (1, 2) (paper 003), got {self.alpha!r}")
        if not 0 < self.gamma < 1:
            raise ValueError(f"gamma must lie in (0, 1) (paper 003), got {self.gamma!r}")
        if not (self.lambda1 >= 0.5 and self.lambda2 >= 0.5):
            raise ValueError(f"lambda1, lambda2 must be >= 0.5 (paper 003), got {self.lambda1!r}, {self.lambda2!r}")


def _smooth_power(s: np.ndarray, gamma: float, v: float) -> tuple[np.ndarray, np.ndarray]:
    """q(s) = s^2 / (s^2 + v) sig^(1-gamma)(s) (the "quadratic continuous function" that removes the
    singularity of sig^(1-gamma) at 0) and its derivative
    q'(s) = (3 - gamma) |s|^(2-gamma) / (s^2 + v) - 2 |s|^(4-gamma) / (s^2 + v)^2 (bounded at s = 0)."""
    a = np.abs(s)
    den = s * s + v
    q = np.sign(s) * a ** (3.0 - gamma) / den
    dq = (3.0 - gamma) * a ** (2.0 - gamma) / den - 2.0 * a ** (4.0 - gamma) / den**2
    return q, dq


class NPBSSMLaw(ChannelLaw):
    """NPBSSM per channel (paper 003, "integral terminal sliding surface", "second-order auxiliary
    differential equation", "virtual controller s_2d", "actual controller u"; implementable reading, a
    reconstruction; docs/MODELS.md, paper 003):

        s1     = k1 e + k2 int_0^t sig^alpha(e) dtau,    s1_dot = k1 e_dot + k2 sig^alpha(e)
        s2d    = -pi / (2 gamma T_c) (lambda1 sig^(1+gamma)(s1) + q_v1(s1))                  (virtual law)
        s2     = s1_dot - s2d
        v      = r_ddot - D_hat - (k2 alpha / k1) |e|^(alpha-1) e_dot
                 + (1 / k1) (s2d_dot - s1 - pi / (2 gamma T_c) (lambda2 sig^(1+gamma)(s2) + q_v2(s2)))

    with q_v(s) = s^2/(s^2 + v) sig^(1-gamma)(s) (:func:`_smooth_power`) and s2d_dot = ds2d/ds1 s1_dot in
    closed form. Where the print is garbled (s_2d on both sides of its own definition, a negative power
    sig^(gamma-1) under the quadratic factor) we implement the predefined-time design the text describes:
    with V1 = s1^2/2 and V2 = V1 + s2^2/2 the laws give V_dot <= -pi/(2 gamma T_c)(lambda V^((2+gamma)/2)
    + ... ) + bounded terms, the Sanchez-Torres / Jimenez-Rodriguez predefined-time form the paper's
    Lyapunov statements use (T_c' < 2 T_c), and the quadratic factor keeps ds2d/ds1 bounded, so neither a
    filter nor a piecewise definition is needed (the paper's non-singularity claim). The -s1 term cancels
    the cross term s1 s2 of V2.
    """

    kernel_law = "npbssm"
    state_name = "integral"

    def __init__(self, gains: NPBSSMGains, shape: tuple[int, int]) -> None:
        super().__init__(shape)
        self.g = gains
        self.integral = np.zeros(shape)

    def start(self, rows: np.ndarray, e: np.ndarray, e_dot: np.ndarray) -> None:
        self.integral[rows] = 0.0

    def command(self, dt, t, e, e_dot, r_ddot, d_hat):
        g = self.g
        c = np.pi / (2.0 * g.gamma * g.Tc)
        sig_a = signed_power(e, g.alpha)
        s1 = g.k1 * e + g.k2 * self.integral
        s1_dot = g.k1 * e_dot + g.k2 * sig_a
        q1, dq1 = _smooth_power(s1, g.gamma, g.v1)
        s2d = -c * (g.lambda1 * signed_power(s1, 1.0 + g.gamma) + q1)
        ds2d = -c * (g.lambda1 * (1.0 + g.gamma) * np.abs(s1) ** g.gamma + dq1)
        s2d_dot = ds2d * s1_dot
        s2 = s1_dot - s2d
        q2, _ = _smooth_power(s2, g.gamma, g.v2)
        reach = -c * (g.lambda2 * signed_power(s2, 1.0 + g.gamma) + q2)
        v = (r_ddot - d_hat - (g.k2 * g.alpha / g.k1) * np.abs(e) ** (g.alpha - 1.0) * e_dot
             + (s2d_dot - s1 + reach) / g.k1)
        self._rate = sig_a
        return v

    def advance(self, dt, hold):
        self.integral += dt * np.where(hold, 0.0, self._rate)


class NPBSSM(DualLoopController):
    """Paper 003's expert: non-singular predefined-time backstepping sliding mode control (NPBSSM) in both
    loops (:class:`NPBSSMLaw`) with the disturbance observer (:class:`PredefinedTimeDisturbanceObserver`),
    in the shared dual-loop structure (:mod:`baselines.quadrotor_trajectory.dual_loop`).

    Position loop: the paper's k1 = k2 = 1, alpha = 1.5, gamma = 0.6, T_c = 3 s; our lambda1 = lambda2 = 1,
    v1 = v2 = 1e-3. Attitude loop (**ours**, the paper gives none): T_c = 0.5 s, six times faster than the
    position loop, k1 = k2 = 1, alpha = 1.5, gamma = 0.6, lambda1 = lambda2 = 1, v1 = v2 = 1e-3.

    :param spec: the env's control spec
    :param num_envs: number of copies
    :param position: position-loop :class:`NPBSSMGains` (the paper's by default)
    :param attitude: attitude-loop :class:`NPBSSMGains` (ours by default)
    :param observer: :class:`ObserverGains`
    """

    law_class = NPBSSMLaw

    def __init__(self, spec: ControlSpec, num_envs: int = 1, position: NPBSSMGains | None = None,
                 attitude: NPBSSMGains | None = None, observer: ObserverGains | None = None) -> None:
        self._observer_gains = observer if observer is not None else ObserverGains()
        super().__init__(spec, num_envs, position, attitude)

    def make_observer(self) -> PredefinedTimeDisturbanceObserver:
        return PredefinedTimeDisturbanceObserver(self._observer_gains, (self.num_envs, 6))

    @classmethod
    def default_gains(cls) -> tuple[NPBSSMGains, NPBSSMGains]:
        return NPBSSMGains(), NPBSSMGains(Tc=0.5)
