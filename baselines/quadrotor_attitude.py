"""Controllers for ``uavgym/QuadrotorAttitude-v0`` (paper 000): the expert, the comparison method and a PID.

All three work from :class:`uavgym.control.Measurement` (measured attitude and rates, the reference with
its derivatives, the torque applied over the last period) and the env's nominal model; none reads hidden
state.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from baselines.command_filter import FiniteTimeCommandFilter
from baselines.observers import MomentumDisturbanceObserver
from uavgym.control import ControlSpec, Measurement, Restarts
from uavgym.kernels import python_of
from uavgym.plants.quadrotor_attitude import AttitudeParams, euler_rate_matrix_inverse, mat_vec


def _act():
    """:func:`baselines.kernels_quadrotor_attitude.backstepping_act`, imported (with numba) on first use."""
    global _ACT
    if _ACT is None:
        from baselines.kernels_quadrotor_attitude import backstepping_act

        _ACT = backstepping_act
    return _ACT


_ACT = None


@dataclass(frozen=True)
class BacksteppingGains:
    """Gains of the finite-time command-filtered backstepping (paper 000, Sec. "Simulation").

    m1 = 2.3746, m2 = 0.6, d1 = 15.6139, d2 = 28.1301, p = 0.99, l1 = l2 = 0.01, rho1 = 5.2404,
    rho2 = 2.1163, eps1 = 10, eps2 = 5 are the paper's. ``virtual_limit`` (alpha_bar_d, rad/s) is **our
    choice**: the paper's Theorem 1 asks for alpha_bar_d >= max |W^-1 Theta_d_dot| (0.21 rad/s on the
    paper's reference); 0.3 rad/s keeps ~40 % margin above it and is active while the initial attitude
    error is removed.
    """

    m1: float = 2.3746
    m2: float = 0.6
    d1: float = 15.6139
    d2: float = 28.1301
    p: float = 0.99
    l1: float = 0.01
    l2: float = 0.01
    rho1: float = 5.2404
    rho2: float = 2.1163
    eps1: float = 10.0
    eps2: float = 5.0
    virtual_limit: float | None = 0.3

    def __post_init__(self) -> None:
        for name in ("m1", "m2", "d1", "d2", "l1", "l2", "rho1", "rho2", "eps1", "eps2"):
            if not getattr(self, name) > 0:
                raise ValueError(f"gain {name} must be > 0, got {getattr(self, name)!r}")
        if not 0.5 < self.p < 1:
            raise ValueError(f"p must lie in (0.5, 1), got {self.p!r}")
        if self.virtual_limit is not None and not self.virtual_limit > 0:
            raise ValueError(f"virtual_limit must be > 0 or None, got {self.virtual_limit!r}")


class FiniteTimeBackstepping:
    """Paper 000's expert: finite-time command-filtered backstepping with virtual-control-law saturation,
    compensation signals and the improved disturbance observer.

    With z1 = Theta - Theta_d, z2 = omega - alpha, gamma_i = z_i - kappa_i (paper, Sec. "Controller
    Design"):

        alpha_d   = W^-1 (Theta_d_dot - d1 z1 - m1 [gamma1]^(2p-1))                      (virtual law)
        alpha, alpha_dot = command filter of sat(alpha_d)                                  (Lemmas 3-5)
        kappa1_dot = -d1 kappa1 + W (alpha - alpha_d) + W kappa2 - l1 sign(kappa1)
        kappa2_dot = -d2 kappa2 - W^T kappa1 - l2 sign(kappa2)
        tau = omega x J omega - d_hat + J (alpha_dot - d2 z2 - m2 [gamma2]^(2p-1) - W^T z1)

    Our reading, and why: as printed, the paper's alpha_d (``-m1 [z1]^p - [gamma1]^(2p-1)``), tau
    (``-m2 [gamma2]^p - [z2]^(2p-1)``) and compensation signals (``+l1 sign``, ``-W^T gamma1``) do not give
    the Lyapunov bound the paper states, ``V2_dot <= -sum(d_i ||gamma_i||^2 + m_i ||gamma_i||^(2p)) + B``.
    The laws above are the reading that does (Farrell et al.'s compensated-error structure, IEEE TAC 54(6),
    2009, with Yu, Shi, Zhao's -l sign(kappa) terms): substituting them gives
    ``gamma1_dot = W gamma2 - d1 gamma1 - m1 [gamma1]^(2p-1) + l1 sign(kappa1)`` and
    ``gamma2_dot = -W^T gamma1 - d2 gamma2 - m2 [gamma2]^(2p-1) + J^-1 (d - d_hat + Delta tau)
    + l2 sign(kappa2)``, whose cross terms cancel in V2. So d_i are the linear gains and m_i the
    finite-time gains of the bound. The disturbance observer is
    :class:`baselines.observers.MomentumDisturbanceObserver`; the command filter is
    :class:`baselines.command_filter.FiniteTimeCommandFilter`. Internal states are integrated with forward
    Euler at the control period.

    :param spec: the env's control spec (sample time, torque limits, nominal inertia)
    :param num_envs: number of copies controlled at once
    :param gains: :class:`BacksteppingGains`; the paper's by default
    """

    law = "expert"
    """The virtual law and rate feedback (a key of :data:`baselines.kernels_quadrotor_attitude.LAWS`): the reading above."""

    def __init__(self, spec: ControlSpec, num_envs: int = 1, gains: BacksteppingGains | None = None) -> None:
        if not isinstance(spec.model, AttitudeParams):
            raise TypeError(f"{type(self).__name__} controls the attitude plant; got a model {type(spec.model).__name__}")
        self.spec = spec
        self.num_envs = num_envs
        self.gains = gains if gains is not None else self.default_gains()
        self.J = spec.model.J
        g = self.gains
        shape = (num_envs, 3)
        self.observer = MomentumDisturbanceObserver(g.eps1, g.eps2, shape)
        self.filter = FiniteTimeCommandFilter(g.rho1, g.rho2, g.virtual_limit, shape)
        self.kappa1 = np.zeros(shape)
        self.kappa2 = np.zeros(shape)
        self._restarts = Restarts(num_envs)
        self.use_kernel = True
        """Run :func:`baselines.kernels_quadrotor_attitude.backstepping_act` compiled (True) or as its Python source (False): the
        same arithmetic (with kernels off, :func:`uavgym.kernels.enabled`, both are the Python source)."""
        self._kernel_cache: tuple | None = None

    @classmethod
    def default_gains(cls) -> BacksteppingGains:
        return BacksteppingGains()

    @property
    def disturbance_estimate(self) -> np.ndarray:
        """d_hat (N, 3), N m, at the last measurement."""
        return self.observer.estimate

    def reset(self, seed: int | None = None, mask: np.ndarray | None = None) -> None:
        """Restart the observer, filter and compensation signals of all copies (or of ``mask``)."""
        self._restarts.request(mask)

    def _kernel_args(self) -> tuple:
        """(J, params, law, has_limit) for the kernel, rebuilt when the gains, spec or inertia change."""
        g, spec, J = self.gains, self.spec, self.J
        cache = self._kernel_cache
        if cache is not None and cache[0] is g and cache[1] is spec and cache[2] is J:
            return cache[3]
        from baselines import kernels_quadrotor_attitude as kernels

        params = np.empty(kernels.NUM_PARAMS)
        params[[kernels.D1, kernels.D2, kernels.M1, kernels.M2, kernels.L1, kernels.L2]] = g.d1, g.d2, g.m1, g.m2, g.l1, g.l2
        params[[kernels.RHO1, kernels.RHO2, kernels.EPS1, kernels.EPS2]] = (
            self.filter.rho1, self.filter.rho2, self.observer.eps1, self.observer.eps2
        )
        limit = self.filter.limit
        params[[kernels.P, kernels.POWER, kernels.LIMIT, kernels.DT]] = g.p, 2 * g.p - 1, np.nan if limit is None else limit, spec.dt
        J_arr = np.ascontiguousarray(np.broadcast_to(np.asarray(J, dtype=float), (3,)))
        args = (J_arr, params, kernels.LAWS[self.law], limit is not None)
        self._kernel_cache = (g, spec, J, args)
        return args

    def act(self, m: Measurement) -> np.ndarray:
        """The torque command (N, 3), N m, for the measurement ``m`` (:func:`baselines.kernels_quadrotor_attitude.backstepping_act`)."""
        J, params, law, has_limit = self._kernel_args()
        obs, filt = self.observer, self.filter
        shape = obs.estimate.shape
        n = shape[0]
        m.check_shapes(f"{type(self).__name__} (attitude plant)", n, 6, 3, shape[1])
        estimate, tau = np.empty(shape), np.empty(shape)
        kernel = _act() if self.use_kernel else python_of(_act())
        kernel(
            m.y, m.reference, m.last_input, m.first, self._restarts.pending, J, params, law, has_limit,
            obs.h_hat, obs.integral, obs.estimate, obs._innovation, obs._rate, filt.x1, filt.x2,
            self.kappa1, self.kappa2, estimate, tau,
        )
        obs.estimate = estimate
        return tau


class LiteratureBackstepping(FiniteTimeBackstepping):
    """Paper 000's "method from literature": the same backstepping, observer and compensation signals with a
    standard finite-time command filter, i.e. without virtual-control-law saturation.

    The paper does not cite it; we read it (docs/MODELS.md, paper 000) as Yu, Shi, Zhao (Automatica 92,
    2018) finite-time command-filtered backstepping with the same disturbance observer: the expert with
    ``virtual_limit = None`` and every other gain equal.
    """

    @classmethod
    def default_gains(cls) -> BacksteppingGains:
        return replace(BacksteppingGains(), virtual_limit=None)


class PrintedLawBackstepping(FiniteTimeBackstepping):
    """Paper 000's expert with its virtual and actual control laws taken literally, as printed:

        alpha_d = W^-1 (Theta_d_dot - m1 [z1]^p - [gamma1]^(2p-1))
        tau = omega x J omega - d_hat + J (alpha_dot - m2 [gamma2]^p - [gamma2]^(2p-1) - W^T z1)

    (with the printed [z2] of the last power corrected to [gamma2], docs/MODELS.md, paper 000). Everything
    else is the expert's. It is not a usable controller: the outer gain is ~3.4 1/s and the inner ~1.6 1/s,
    too weak for the 0.5 N m disturbances. It is here so that ``uavgym reproduce 000`` can show why we read
    the gains as :class:`FiniteTimeBackstepping` does.
    """

    law = "printed"


@dataclass(frozen=True)
class PIDGains:
    """Gains of :class:`CascadedPID` (our tuning, see its docstring).

    :param angle_p: outer-loop proportional gain on the attitude error (1/s)
    :param rate_p: inner-loop proportional gain on the rate error (1/s), multiplied by J
    :param rate_i: inner-loop integral gain on the rate error (1/s^2), multiplied by J
    :param angle_i: outer-loop integral gain on the attitude error (1/s^2)
    """

    angle_p: float = 10.0
    angle_i: float = 5.0
    rate_p: float = 40.0
    rate_i: float = 300.0


class CascadedPID:
    """Cascaded attitude PID, the baseline every quadrotor user knows (PX4/ArduPilot structure).

        omega_c = W^-1 (Theta_d_dot + Kp_a (Theta_d - Theta) + Ki_a int (Theta_d - Theta))
        tau     = J (Kp_w (omega_c - omega) + Ki_w int (omega_c - omega))

    The angle loop is PI with rate feed-forward, the rate loop PI, both scaled by the nominal inertia.
    Integrators stop integrating on an axis while its torque command is saturated (clamping anti-windup).
    Gains are **our tuning** on ``nominal`` and ``paper``: the rate loop at ~40 rad/s, inside the
    314 rad/s Nyquist limit of the 10 ms control period, the angle loop 4x slower, and integral gains
    that remove the sinusoidal disturbances without visible overshoot in ``paper-step``.
    No disturbance observer and no model beyond J.

    :param spec: the env's control spec
    :param num_envs: number of copies
    :param gains: :class:`PIDGains`
    """

    def __init__(self, spec: ControlSpec, num_envs: int = 1, gains: PIDGains | None = None) -> None:
        if not isinstance(spec.model, AttitudeParams):
            raise TypeError(f"CascadedPID controls the attitude plant; got a model {type(spec.model).__name__}")
        self.spec = spec
        self.gains = gains if gains is not None else PIDGains()
        self.J = spec.model.J
        self.limit = np.asarray(spec.input_high)
        self.angle_integral = np.zeros((num_envs, 3))
        self.rate_integral = np.zeros((num_envs, 3))
        self._restarts = Restarts(num_envs)

    def reset(self, seed: int | None = None, mask: np.ndarray | None = None) -> None:
        self._restarts.request(mask)

    def act(self, m: Measurement) -> np.ndarray:
        g, dt = self.gains, self.spec.dt
        start = self._restarts.take(m.first)
        self.angle_integral[start] = 0.0
        self.rate_integral[start] = 0.0
        attitude, omega = m.y[:, :3], m.y[:, 3:]
        angle_error = m.reference[:, 0] - attitude
        euler_rate = m.reference[:, 1] + g.angle_p * angle_error + g.angle_i * self.angle_integral
        omega_c = mat_vec(euler_rate_matrix_inverse(attitude), euler_rate)
        rate_error = omega_c - omega
        tau = self.J * (g.rate_p * rate_error + g.rate_i * self.rate_integral)
        free = np.abs(tau) < self.limit
        self.rate_integral += dt * np.where(free, rate_error, 0.0)
        self.angle_integral += dt * np.where(free, angle_error, 0.0)
        return tau
