"""The four rivals of paper 003's Table 1 for ``uavgym/QuadrotorTrajectory-v0`` (ITBSSM, ABS, EVBSSM, CLBS):
standard forms of each (the paper gives no equations for them), in both loops of the shared dual-loop
structure (:mod:`baselines.quadrotor_trajectory.dual_loop`) on the same linear backstepping gains c1, c2 of each
loop (:data:`POSITION_BACKSTEPPING`, :data:`ATTITUDE_BACKSTEPPING`); no observer. Tuning: the package
docstring (:mod:`baselines.quadrotor_trajectory`). ``act`` runs compiled (:mod:`baselines.kernels_quadrotor_trajectory`);
the law classes here hold the gains and state and are the tests' oracle."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baselines.command_filter import signed_power
from baselines.quadrotor_trajectory.dual_loop import ChannelLaw, DualLoopController, LoopGains, sat_unit
from uavgym.validation import require_nonnegative, require_positive


@dataclass(frozen=True)
class BacksteppingGains6(LoopGains):
    """Linear backstepping gains shared by the rivals: e2 = e_dot + c1 e, and c2 on e2 (1/s)."""

    c1: float = 2.0
    c2: float = 4.0

    def _check(self) -> None:
        for name, value in vars(self).items():
            if isinstance(value, float):
                require_nonnegative(f"gain {name}", value)
        require_positive("c1", self.c1)
        require_positive("c2", self.c2)

    def __post_init__(self) -> None:
        self._check()


POSITION_BACKSTEPPING = dict(c1=2.0, c2=4.0)
"""c1, c2 of the rivals' position loop (1/s; our choice, shared)."""
ATTITUDE_BACKSTEPPING = dict(c1=12.0, c2=24.0)
"""c1, c2 of the rivals' attitude loop (1/s; our choice, shared: six times the position loop)."""


@dataclass(frozen=True)
class ITBSSMGains(BacksteppingGains6):
    """ITBSSM gains: c1, c2 (shared), integral-terminal weight c3 and power rho = q/p, proportional reaching
    gain k_s, switching gain k with boundary layer phi."""

    c3: float = 1.0
    rho: float = 0.6
    k_s: float = 2.0
    k: float = 1.0
    phi: float = 0.1


class ITBSSMLaw(ChannelLaw):
    """Integral terminal backstepping sliding mode (ITBSSM), per channel:

        e2 = e_dot + c1 e                               (backstepping: virtual velocity r_dot - c1 e)
        s  = e2 + c3 int_0^t sig^rho(e2) dtau,  0 < rho < 1   (integral terminal sliding surface)
        v  = r_ddot - c1 e_dot - e - c3 sig^rho(e2) - k_s s - k sat(s / phi)

    so that s_dot = -e - k_s s - k sat(s/phi) + d. Sources: the integral terminal sliding surface of Chiu,
    "Derivative and integral terminal sliding mode control for a class of MIMO nonlinear systems",
    Automatica 48(2), 2012; backstepping with a sliding surface on the second error as in Bouabdallah &
    Siegwart, "Backstepping and sliding-mode techniques applied to an indoor micro quadrotor", ICRA 2005;
    the boundary layer sat(s/phi) of Slotine & Li, *Applied Nonlinear Control*, 1991, sec. 7.3.
    """

    kernel_law = "itbssm"
    state_name = "integral"

    def __init__(self, gains: ITBSSMGains, shape: tuple[int, int]) -> None:
        super().__init__(shape)
        self.g = gains
        self.integral = np.zeros(shape)

    def start(self, rows, e, e_dot):
        self.integral[rows] = 0.0

    def command(self, dt, t, e, e_dot, r_ddot, d_hat):
        g = self.g
        e2 = e_dot + g.c1 * e
        p = signed_power(e2, g.rho)
        s = e2 + g.c3 * self.integral
        self._rate = p
        return r_ddot - g.c1 * e_dot - e - g.c3 * p - g.k_s * s - g.k * sat_unit(s / g.phi)

    def advance(self, dt, hold):
        self.integral += dt * np.where(hold, 0.0, self._rate)


class ITBSSM(DualLoopController):
    """ITBSSM rival (:class:`ITBSSMLaw`) in both loops of the shared structure; no observer."""

    law_class = ITBSSMLaw

    @classmethod
    def default_gains(cls) -> tuple[ITBSSMGains, ITBSSMGains]:
        return (ITBSSMGains(**POSITION_BACKSTEPPING, k=1.5, phi=0.1),
                ITBSSMGains(**ATTITUDE_BACKSTEPPING, c3=6.0, k_s=12.0, k=1.5, phi=0.1))


@dataclass(frozen=True)
class ABSGains(BacksteppingGains6):
    """ABS gains: c1, c2 (shared) and the adaptation gain gamma_a."""

    gamma_a: float = 2.0


class ABSLaw(ChannelLaw):
    """Adaptive backstepping (ABS), per channel, with the disturbance treated as an unknown constant theta:

        e2 = e_dot + c1 e,   v = r_ddot - c1 e_dot - e - c2 e2 - theta_hat,   theta_hat_dot = gamma_a e2

    V = e^2/2 + e2^2/2 + (theta - theta_hat)^2 / (2 gamma_a) gives V_dot = -c1 e^2 - c2 e2^2 for constant
    theta (Krstic, Kanellakopoulos, Kokotovic, *Nonlinear and Adaptive Control Design*, Wiley 1995,
    ch. 3-4; the adaptive backstepping quadrotor form of e.g. Fang & Gao, "Adaptive integral backstepping
    control of a micro-quadrotor", ICIS 2011). Forward Euler at the control period.
    """

    kernel_law = "abs"
    state_name = "theta_hat"

    def __init__(self, gains: ABSGains, shape: tuple[int, int]) -> None:
        super().__init__(shape)
        self.g = gains
        self.theta_hat = np.zeros(shape)

    def start(self, rows, e, e_dot):
        self.theta_hat[rows] = 0.0

    def command(self, dt, t, e, e_dot, r_ddot, d_hat):
        g = self.g
        e2 = e_dot + g.c1 * e
        self._rate = g.gamma_a * e2
        return r_ddot - g.c1 * e_dot - e - g.c2 * e2 - self.theta_hat

    def advance(self, dt, hold):
        self.theta_hat += dt * np.where(hold, 0.0, self._rate)


class ABS(DualLoopController):
    """ABS rival (:class:`ABSLaw`) in both loops of the shared structure; its adaptive estimate replaces the
    observer."""

    law_class = ABSLaw

    @classmethod
    def default_gains(cls) -> tuple[ABSGains, ABSGains]:
        return ABSGains(**POSITION_BACKSTEPPING, gamma_a=2.0), ABSGains(**ATTITUDE_BACKSTEPPING, gamma_a=20.0)


@dataclass(frozen=True)
class EVBSSMGains(BacksteppingGains6):
    """EVBSSM gains: c1 (shared), c2 as the proportional reaching gain, the exponential reaching law's k,
    delta0 in (0, 1), a and p, and the boundary layer phi."""

    k: float = 1.0
    delta0: float = 0.2
    a: float = 10.0
    p: float = 1.0
    phi: float = 0.1


class EVBSSMLaw(ChannelLaw):
    """Backstepping sliding mode with an exponential variable-gain reaching law (EVBSSM), per channel:

        s = e2 = e_dot + c1 e,
        v = r_ddot - c1 e_dot - e - c2 s - k / N(s) sat(s / phi),  N(s) = delta0 + (1 - delta0) exp(-a |s|^p)

    so that s_dot = -e - c2 s - k/N(s) sat(s/phi) + d: the switching gain grows from k to k/delta0 as |s|
    grows and falls back to k near the surface (Fallaha, Saad, Kanaan, Al-Haddad, "Sliding-mode robot
    control with exponential reaching law", IEEE Trans. Ind. Electron. 58(2), 2011, eq. 9), with the
    boundary layer of Slotine & Li (1991) against chattering.
    """

    kernel_law = "evbssm"

    def __init__(self, gains: EVBSSMGains, shape: tuple[int, int]) -> None:
        super().__init__(shape)
        self.g = gains

    def command(self, dt, t, e, e_dot, r_ddot, d_hat):
        g = self.g
        s = e_dot + g.c1 * e
        N = g.delta0 + (1.0 - g.delta0) * np.exp(-g.a * np.abs(s) ** g.p)
        return r_ddot - g.c1 * e_dot - e - g.c2 * s - g.k / N * sat_unit(s / g.phi)


class EVBSSM(DualLoopController):
    """EVBSSM rival (:class:`EVBSSMLaw`) in both loops of the shared structure; no observer."""

    law_class = EVBSSMLaw

    @classmethod
    def default_gains(cls) -> tuple[EVBSSMGains, EVBSSMGains]:
        return (EVBSSMGains(**POSITION_BACKSTEPPING, k=1.0, phi=0.1),
                EVBSSMGains(**ATTITUDE_BACKSTEPPING, k=1.0, phi=0.1))


@dataclass(frozen=True)
class CLBSGains(BacksteppingGains6):
    """CLBS gains: c1, c2 (shared), and the performance funnel rho(t) = (rho0 - rho_inf) e^(-l t) + rho_inf
    with rho0 = rho0_factor |e(0)| + rho0_min per channel (so the initial error lies inside it)."""

    rho_inf: float = 0.05
    rate: float = 1.0
    rho0_factor: float = 1.5
    rho0_min: float = 0.5


XI_LIMIT = 0.995
"""|e / rho| is clipped to this before the transformation (our guard against leaving the funnel)."""


class CLBSLaw(ChannelLaw):
    """Prescribed-performance (constrained) backstepping (CLBS), per channel.

    With the funnel rho(t), xi = e / rho and the transformed error eps = artanh(xi) (Bechlioulis &
    Rovithakis, "Robust adaptive control of feedback linearizable MIMO nonlinear systems with prescribed
    performance", IEEE Trans. Autom. Control 53(9), 2008):

        e_dot_d = xi rho_dot - c1 rho (1 - xi^2) eps       (so eps_dot = -c1 eps on the virtual law)
        e2      = e_dot - e_dot_d
        v       = r_ddot + d/dt(e_dot_d) - c2 e2 - eps / (rho (1 - xi^2))

    V = eps^2/2 + e2^2/2 gives V_dot = -c1 eps^2 - c2 e2^2 (+ d e2): the last term of v cancels the cross
    term, as in the time-varying barrier-Lyapunov backstepping of Tee, Ge, Tay, "Control of nonlinear
    systems with time-varying output constraints", Automatica 47(11), 2011. d/dt(e_dot_d) is in closed
    form from xi_dot = (e_dot - xi rho_dot) / rho. The funnel starts at rho0 = rho0_factor |e(0)| +
    rho0_min per channel (our choice).
    """

    kernel_law = "clbs"
    state_name = "rho0"
    kernel_constants = (XI_LIMIT,)

    def __init__(self, gains: CLBSGains, shape: tuple[int, int]) -> None:
        super().__init__(shape)
        self.g = gains
        self.rho0 = np.ones(shape)

    def start(self, rows, e, e_dot):
        self.rho0[rows] = self.g.rho0_factor * np.abs(e[rows]) + self.g.rho0_min

    def command(self, dt, t, e, e_dot, r_ddot, d_hat):
        g = self.g
        decay = np.exp(-g.rate * t)[:, None]
        span = self.rho0 - g.rho_inf
        rho = span * decay + g.rho_inf
        rho_dot = -g.rate * span * decay
        rho_ddot = g.rate**2 * span * decay
        xi = np.clip(e / rho, -XI_LIMIT, XI_LIMIT)
        one = 1.0 - xi * xi
        eps = np.arctanh(xi)
        xi_dot = (e_dot - xi * rho_dot) / rho
        ed_d = xi * rho_dot - g.c1 * rho * one * eps
        ed_d_dot = (xi_dot * rho_dot + xi * rho_ddot
                    - g.c1 * (rho_dot * one * eps - 2.0 * rho * xi * xi_dot * eps + rho * xi_dot))
        e2 = e_dot - ed_d
        return r_ddot + ed_d_dot - g.c2 * e2 - eps / (rho * one)


class CLBS(DualLoopController):
    """CLBS rival (:class:`CLBSLaw`) in both loops of the shared structure; no observer."""

    law_class = CLBSLaw

    @classmethod
    def default_gains(cls) -> tuple[CLBSGains, CLBSGains]:
        """Our choice. First try: position rho_inf = 0.05, l = 1; attitude rho_inf = 0.02 rad, l = 4,
        rho0_min = 0.2: on ``paper-nominal`` the attitude error left its funnel during the 5.4 m climb and
        the vehicle flipped; widened once to the values below."""
        return (CLBSGains(**POSITION_BACKSTEPPING, rho_inf=0.1, rate=0.5),
                CLBSGains(**ATTITUDE_BACKSTEPPING, rho_inf=0.1, rate=2.0, rho0_min=0.5))
