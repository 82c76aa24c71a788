"""Controllers for ``uavgym/QuadrotorTrajectory-v0`` (paper 003): the NPBSSM expert and the four rivals of
its Table 1 (ITBSSM, ABS, EVBSSM, CLBS).

All five share one dual-loop structure, written once in :class:`DualLoopController`:

1. **Position loop.** A per-axis *channel law* (the part that differs between the five controllers) turns
   the position error into commanded accelerations a_x, a_y, a_z for x_ddot = a + d; the virtual inputs of
   paper 003 are u_x = m a_x, u_y = m a_y, u_z = m (a_z + g) (our reading: the paper's u_z definition
   leaves out g; docs/MODELS.md, paper 003). The commanded accelerations are clipped to the vehicle's envelope
   (:func:`acceleration_envelope`, our choice: the paper's simulation has no thrust limits), and every
   integrator or adaptive state of a channel law holds still while its channel is clipped (conditional
   integration, the standard anti-windup of Astrom & Hagglund, *Advanced PID Control*, ISA 2006, sec. 3.5).
2. **Decoupling** (paper 003, "desired attitude angles"; :func:`attitude_from_virtual`): theta_d, phi_d and
   U1 from u_x, u_y, u_z and psi_d.
3. **Attitude-command filter** (:class:`AttitudeCommandFilter`): phi_d, theta_d have no analytic
   derivatives here, so a critically damped second-order linear filter gives the commanded angles with
   their first and second derivatives (our choice, the same for all five controllers; psi_d and its
   derivatives come from the reference).
4. **Attitude loop.** The same kind of channel law on phi, theta, psi (with its own gains) gives angular
   accelerations; U2..U4 = I (a - gyroscopic terms) inverts paper 003's rotational equations.
5. **Mixer with attitude priority** (:func:`allocate_thrusts`): F1..F4 = M^-1 U (paper 003's rotor mapping,
   :func:`uavgym.plants.quadrotor_6dof.inputs_to_thrusts`), with U1 first moved into the range where the
   torques U2..U4 still fit inside the rotor limits (our choice; without it a large thrust demand saturates
   all four rotors and removes every torque).

Every channel law acts on a double integrator e_ddot = v + d - r_ddot (e the channel's error, v the
commanded acceleration, r the channel's reference), batch-first on arrays (N, 3). Only NPBSSM has a
disturbance observer (the paper's design); the rivals rely on their own robust terms, as their standard
forms do.

Tuning (the same effort for each, our procedure, one hand-set pass and no search on the test scenario):
the four rivals share the linear backstepping gains c1, c2 of each loop (:data:`POSITION_BACKSTEPPING`,
:data:`ATTITUDE_BACKSTEPPING`: position 2 and 4 1/s, attitude 12 and 24 1/s, the attitude loop six times
faster and well inside the 200 Hz control rate), and each rival's robust term is sized by the same rule,
to cover the bound of the paper's disturbance (|D| <= 1.06 m/s^2): switching gains k >= 1 m/s^2 with a
0.1 boundary layer (ITBSSM, EVBSSM), an adaptation rate that follows a 1 rad/s disturbance (ABS), a funnel
that starts around the initial error and settles at 0.1 (CLBS). NPBSSM's position-loop gains are the
paper's; its other parameters (lambda, v, the attitude loop's T_c, the observer) got one hand-set pass
too. The funnels of CLBS were widened once after the first try left the funnel and diverged (recorded in
:meth:`CLBS.default_gains`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baselines.command_filter import signed_power
from uavgym.control import ControlSpec, Measurement, Restarts
from uavgym.effects.saturation import saturate
from uavgym.angles import wrap_angle
from uavgym.plants.quadrotor_6dof import QuadrotorParams, accelerations, gyroscopic_terms, inputs_to_thrusts, thrusts_to_inputs
from uavgym.validation import require_nonnegative, require_positive

MAX_TILT_COMMAND = 0.6
"""|phi_d|, |theta_d| are saturated at this (rad, ~34 deg): our choice, half the env's 1.2 rad bound."""

MIN_VERTICAL_FRACTION = 0.2
"""u_z is kept >= this fraction of m g, so theta_d, phi_d stay defined (our choice)."""


# ----------------------------------------------------------------------------------------------------------
# shared pieces


def attitude_from_virtual(u: np.ndarray, psi_d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """theta_d, phi_d and U1 from the virtual inputs u = [u_x, u_y, u_z] (N, 3) and psi_d (N,) (paper 003):

        theta_d = arctan((u_x cos psi_d + u_y sin psi_d) / u_z)
        phi_d   = arctan(cos theta_d (u_x sin psi_d - u_y cos psi_d) / u_z)
        U1      = u_z / (cos phi_d cos theta_d)

    Exact inverse of :func:`virtual_from_attitude` at psi = psi_d for u_z > 0.

    :return: (phi_d, theta_d, U1), each (N,)
    """
    ux, uy, uz = u[:, 0], u[:, 1], u[:, 2]
    cy, sy = np.cos(psi_d), np.sin(psi_d)
    theta_d = np.arctan((ux * cy + uy * sy) / uz)
    phi_d = np.arctan(np.cos(theta_d) * (ux * sy - uy * cy) / uz)
    U1 = uz / (np.cos(phi_d) * np.cos(theta_d))
    return phi_d, theta_d, U1


def virtual_from_attitude(U1: np.ndarray, attitude: np.ndarray) -> np.ndarray:
    """u_x, u_y, u_z (N, 3) of paper 003 for a total thrust U1 (N,) and attitude [phi, theta, psi] (N, 3):

        u_x = U1 (c_phi s_theta c_psi + s_phi s_psi), u_y = U1 (c_phi s_theta s_psi - s_phi c_psi),
        u_z = U1 c_phi c_theta.
    """
    from uavgym.plants.quadrotor_6dof import thrust_direction

    return U1[:, None] * thrust_direction(attitude)


def allocate_thrusts(U: np.ndarray, model: QuadrotorParams) -> np.ndarray:
    """Rotor thrusts F1..F4 (N, 4) for body inputs U (N, 4), keeping the torques U2..U4 where possible.

    F = U1/4 + F_tau with F_tau = M^-1 [0, U2, U3, U4]; U1/4 is clipped into
    [F_min - min F_tau, F_max - max F_tau], the interval in which no rotor leaves [F_min, F_max] (when the
    torques alone do not fit, the interval is empty and U1/4 goes to its middle; the env then clips the
    torques). Our choice, shared by the five controllers: the priority that flight-control mixers give to
    attitude (e.g. PX4's multicopter mixer, "desaturation" of the thrust).
    """
    torque_only = U.copy()
    torque_only[:, 0] = 0.0
    F_tau = inputs_to_thrusts(torque_only, model.arm_length, model.drag_coefficient)
    lo = model.thrust_min - np.min(F_tau, axis=1)
    hi = model.thrust_max - np.max(F_tau, axis=1)
    quarter = U[:, 0] / 4.0
    quarter = np.where(lo <= hi, np.clip(quarter, lo, np.maximum(lo, hi)), 0.5 * (lo + hi))
    return quarter[:, None] + F_tau


class AttitudeCommandFilter:
    """Critically damped second-order filter of the commanded roll and pitch (our choice):

        c_ddot = w^2 (r - c) - 2 w c_dot,

    integrated with semi-implicit Euler at the control period; outputs c, c_dot, c_ddot. It starts at the
    first command with zero rate. w = 40 rad/s: the lag 2/w = 50 ms is a quarter of the attitude loop's time
    constant scale and 1/5 of the Nyquist rate of the 5 ms period.

    :param omega: natural frequency w (rad/s)
    :param shape: (N, k)
    """

    def __init__(self, omega: float, shape: tuple[int, int]) -> None:
        self.omega = float(omega)
        self.c = np.zeros(shape)
        self.c_dot = np.zeros(shape)

    def step(self, dt: float, r: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self.c[start] = r[start]
        self.c_dot[start] = 0.0
        w = self.omega
        c_ddot = w * w * (r - self.c) - 2.0 * w * self.c_dot
        out = (self.c.copy(), self.c_dot.copy(), c_ddot)
        self.c_dot = self.c_dot + dt * c_ddot
        self.c = self.c + dt * self.c_dot
        return out


def sat_unit(x: np.ndarray) -> np.ndarray:
    """The boundary-layer saturation sat(x) = clip(x, -1, 1) (via :func:`uavgym.effects.saturation.saturate`)."""
    return saturate(x, 1.0)


ENVELOPE_FRACTION = 0.8
"""The position loop may ask for at most this fraction of the total rotor thrust (our choice: the rest is
left to the attitude torques)."""


def acceleration_envelope(model: QuadrotorParams) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper limits (3,) of the commanded accelerations [a_x, a_y, a_z] (m/s^2), our choice:
    horizontal +-g tan(MAX_TILT_COMMAND) (what the largest commanded tilt gives at hover thrust), vertical
    from -ENVELOPE_FRACTION g to ENVELOPE_FRACTION 4 F_max / m - g."""
    g = model.gravity
    horizontal = g * np.tan(MAX_TILT_COMMAND)
    up = ENVELOPE_FRACTION * 4.0 * model.thrust_max / model.mass - g
    return np.array([-horizontal, -horizontal, -ENVELOPE_FRACTION * g]), np.array([horizontal, horizontal, up])


class ChannelLaw:
    """One controller's law for three channels e_ddot = v + d - r_ddot, batch-first.

    Subclasses implement :meth:`command` (which must not change the law's state) and :meth:`advance`
    (which integrates it over one period, holding the channels in ``hold``); :meth:`start` re-initialises
    the copies in a boolean mask.
    """

    def __init__(self, shape: tuple[int, int]) -> None:
        self.shape = shape

    def advance(self, dt: float, hold: np.ndarray) -> None:
        """Integrate the law's internal states over one period, except where ``hold`` (N, 3) is True."""

    def start(self, rows: np.ndarray, e: np.ndarray, e_dot: np.ndarray) -> None:
        """Re-initialise copies ``rows`` (bool (N,)) at errors e, e_dot (N, 3)."""

    def command(self, dt: float, t: np.ndarray, e: np.ndarray, e_dot: np.ndarray, r_ddot: np.ndarray,
                d_hat: np.ndarray) -> np.ndarray:
        """Commanded acceleration v (N, 3) for errors e, e_dot, reference acceleration r_ddot and the
        disturbance estimate d_hat (zeros for controllers without an observer)."""
        raise NotImplementedError


@dataclass(frozen=True)
class LoopGains:
    """Base class of the gains of one loop (a frozen dataclass per controller)."""


class DualLoopController:
    """The dual-loop structure shared by the five controllers (module docstring, steps 1-5).

    Subclasses set :attr:`law_class`, :meth:`default_gains` (position-loop and attitude-loop gains) and
    whether they use the disturbance observer.

    :param spec: the env's control spec (sample time, thrust limits, nominal model)
    :param num_envs: number of copies controlled at once
    :param position: gains of the position loop (the subclass's default if None)
    :param attitude: gains of the attitude loop (the subclass's default if None)
    """

    law_class: type[ChannelLaw] = ChannelLaw
    uses_observer = False
    filter_omega = 40.0

    def __init__(self, spec: ControlSpec, num_envs: int = 1, position: LoopGains | None = None,
                 attitude: LoopGains | None = None) -> None:
        if not isinstance(spec.model, QuadrotorParams):
            raise TypeError(f"{type(self).__name__} controls the 6-DOF quadrotor; got a model {type(spec.model).__name__}")
        if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        self.spec = spec
        self.model = spec.model
        self.num_envs = int(num_envs)
        default_position, default_attitude = self.default_gains()
        self.position_gains = position if position is not None else default_position
        self.attitude_gains = attitude if attitude is not None else default_attitude
        shape = (self.num_envs, 3)
        self.position_law = self.law_class(self.position_gains, shape)
        self.attitude_law = self.law_class(self.attitude_gains, shape)
        self.command_filter = AttitudeCommandFilter(self.filter_omega, (self.num_envs, 2))
        self.observer = PredefinedTimeDisturbanceObserver(self.observer_gains(), (self.num_envs, 6)) \
            if self.uses_observer else None
        self._restarts = Restarts(self.num_envs)
        self.last_attitude_command = np.zeros((self.num_envs, 3))
        self.envelope = acceleration_envelope(self.model)

    @classmethod
    def default_gains(cls) -> tuple[LoopGains, LoopGains]:
        raise NotImplementedError

    def observer_gains(self) -> "ObserverGains":
        return ObserverGains()

    @property
    def disturbance_estimate(self) -> np.ndarray:
        """D_hat (N, 6) at the last measurement (zeros without an observer): d1..d3 in m/s^2, d4..d6 in
        rad/s^2."""
        if self.observer is None:
            return np.zeros((self.num_envs, 6))
        return self.observer.estimate

    def reset(self, seed: int | None = None, mask: np.ndarray | None = None) -> None:
        """Restart the channel laws, filter and observer of all copies (or of ``mask``)."""
        self._restarts.request(mask)

    def act(self, m: Measurement) -> np.ndarray:
        p, dt = self.model, self.spec.dt
        y, ref = m.y, m.reference
        start = self._restarts.take(m.first)

        d_hat = np.zeros((self.num_envs, 6))
        if self.observer is not None:
            d_hat = self.observer.update(dt, y, m.last_input, start, p)

        # 1. position loop
        e_p = y[:, 0:3] - ref[:, 0, 0:3]
        e_p_dot = y[:, 6:9] - ref[:, 1, 0:3]
        self.position_law.start(start, e_p, e_p_dot)
        a_raw = self.position_law.command(dt, m.t, e_p, e_p_dot, ref[:, 2, 0:3], d_hat[:, 0:3])
        center = 0.5 * (self.envelope[0] + self.envelope[1])
        half = 0.5 * (self.envelope[1] - self.envelope[0])
        a = center + saturate(a_raw - center, half)
        self.position_law.advance(dt, a != a_raw)
        u = p.mass * a
        u[:, 2] = np.maximum(u[:, 2] + p.mass * p.gravity, MIN_VERTICAL_FRACTION * p.mass * p.gravity)

        # 2. decoupling
        psi_d = ref[:, 0, 3]
        phi_d, theta_d, U1 = attitude_from_virtual(u, psi_d)
        tilt = np.stack([phi_d, theta_d], axis=1)
        tilt = saturate(tilt, MAX_TILT_COMMAND)
        U1 = u[:, 2] / (np.cos(tilt[:, 0]) * np.cos(tilt[:, 1]))

        # 3. attitude-command filter
        c, c_dot, c_ddot = self.command_filter.step(dt, tilt, start)
        att_ref = np.concatenate([c, psi_d[:, None]], axis=1)
        att_ref_dot = np.concatenate([c_dot, ref[:, 1, 3:4]], axis=1)
        att_ref_ddot = np.concatenate([c_ddot, ref[:, 2, 3:4]], axis=1)
        self.last_attitude_command = att_ref

        # 4. attitude loop
        e_a = y[:, 3:6] - att_ref
        e_a[:, 2] = wrap_angle(e_a[:, 2])
        e_a_dot = y[:, 9:12] - att_ref_dot
        self.attitude_law.start(start, e_a, e_a_dot)
        alpha = self.attitude_law.command(dt, m.t, e_a, e_a_dot, att_ref_ddot, d_hat[:, 3:6])
        self.attitude_law.advance(dt, np.zeros(alpha.shape, dtype=bool))
        torque = p.J * (alpha - gyroscopic_terms(y[:, 9:12], p.J))

        # 5. mixer with attitude priority
        return allocate_thrusts(np.concatenate([U1[:, None], torque], axis=1), p)


# ----------------------------------------------------------------------------------------------------------
# NPBSSM (the paper's expert) and its disturbance observer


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
    f(x, U) the nominal model's accelerations (:func:`uavgym.plants.quadrotor_6dof.accelerations`) under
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
        self.estimate = (g.iota * sigma + g.zeta * np.tanh(g.eta * sigma / (np.abs(sigma) + g.beta))
                         + g.k_l * signed_power(sigma, g.l) + g.k_r * signed_power(sigma, g.r))
        self.estimate[start] = 0.0
        self._previous = y.copy()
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
        self.integral = self.integral + dt * np.where(hold, 0.0, self._rate)


class NPBSSM(DualLoopController):
    """Paper 003's expert: non-singular predefined-time backstepping sliding mode control (NPBSSM) in both
    loops (:class:`NPBSSMLaw`) with the disturbance observer (:class:`PredefinedTimeDisturbanceObserver`),
    in the shared dual-loop structure (module docstring).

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
    uses_observer = True

    def __init__(self, spec: ControlSpec, num_envs: int = 1, position: NPBSSMGains | None = None,
                 attitude: NPBSSMGains | None = None, observer: ObserverGains | None = None) -> None:
        self._observer_gains = observer if observer is not None else ObserverGains()
        super().__init__(spec, num_envs, position, attitude)

    def observer_gains(self) -> ObserverGains:
        return self._observer_gains

    @classmethod
    def default_gains(cls) -> tuple[NPBSSMGains, NPBSSMGains]:
        return NPBSSMGains(), NPBSSMGains(Tc=0.5)


# ----------------------------------------------------------------------------------------------------------
# the four rivals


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
        self.integral = self.integral + dt * np.where(hold, 0.0, self._rate)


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
        self.theta_hat = self.theta_hat + dt * np.where(hold, 0.0, self._rate)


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


CONTROLLERS = {"paper": NPBSSM, "itbssm": ITBSSM, "abs": ABS, "evbssm": EVBSSM, "clbs": CLBS}
"""Name -> class, as registered in :data:`baselines.EXPERTS` (``"paper"`` is NPBSSM)."""

