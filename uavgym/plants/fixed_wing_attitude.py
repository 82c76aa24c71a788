"""Fixed-wing aircraft as a body-axis 6-DOF rigid body (paper 001's plant; our choice, docs/MODELS.md).

Flat, non-rotating Earth, NED axes, thrust along the body x axis (Stevens, Lewis & Johnson, *Aircraft
Control and Simulation*, 3rd ed., 2016, eqs. 1.7-18 to 1.7-21; Beard & McLain, *Small Unmanned Aircraft*,
2012, eqs. 3.14-3.17):

    p_ned_dot       = C_nb [u, v, w]
    [u, v, w]_dot   = [r v - q w, p w - r u, q u - p v] + (F_aero + F_thrust + F_gravity) / m
    phi_dot         = p + tan(theta) (q sin(phi) + r cos(phi))
    theta_dot       = q cos(phi) - r sin(phi)
    psi_dot         = (q sin(phi) + r cos(phi)) / cos(theta)
    [p, q, r]_dot   = J^-1 (M_aero + sat(tau) - omega x J omega) + d2

State ``x = [p_n, p_e, p_d, u, v, w, phi, theta, psi, p, q, r]`` (m, m/s, rad, rad/s; u, v, w the ground
velocity in body axes). The input ``tau = [L_c, M_c, N_c]`` is the control moment (N m) (our choice,
docs/MODELS.md, paper 001: moments keep g2 = J^-1 a known gain and the references feasible; with Aerosonde
surface derivatives a 10 deg sideslip needs ~1.4 rad of rudder). ``d2`` is paper 001's additive
angular-acceleration disturbance.

**Air data.** Gusts enter through the air-relative velocity ``[u_r, v_r, w_r] = [u, v, w] - w_gust`` (gust
components in body axes, Beard & McLain eq. 4.9): V_a = |.|, alpha = atan2(w_r, u_r), beta = asin(v_r / V_a).
The wind-axis angles follow from C_wn = C_wb C_bn = R_x(mu) R_y(gamma) R_z(chi) (Stevens et al., Sec. 2.4):
mu = atan2(C_wn[1,2], C_wn[2,2]), gamma = -asin(C_wn[0,2]); with
C_bw = [[ca cb, -ca sb, -sa], [sb, cb, 0], [sa cb, -sa sb, ca]]. paper 001's chi1 = [alpha, beta, mu] and
chi2 = [p, q, r].

**Aerodynamics** (Beard & McLain Sec. 4.2 and App. E, the Aerosonde set, linear in alpha, with the drag
polar): lift L = qbar S (C_L0 + C_La alpha), drag D = qbar S (C_D0 + C_L^2 / (pi e AR)), side force along the
wind y axis Y = qbar S C_Yb beta, acting as [-D, Y, -L] in wind axes; moments
L_a = qbar S b (C_lb beta + C_lp b p / 2V + C_lr b r / 2V), M_a = qbar S c (C_m0 + C_ma alpha + C_mq c q / 2V),
N_a = qbar S b (C_nb beta + C_np b p / 2V + C_nr b r / 2V), qbar = rho V_a^2 / 2 with the ISA density at
the aircraft's altitude (:func:`isa_density`). The Aerosonde's C_l0 = C_n0 = 0, and we use only the
coefficients :class:`FixedWingParams` lists (no C_Lq, C_Yp, C_Yr).

**Thrust** (our choice): an autothrottle holds the airspeed, T = clip(T_trim + m k_V (V_ref - V_a), 0,
T_max), T_trim the thrust of :func:`trim`, k_V = 0.5 1/s, T_max = 0.5 m g.

**Mass and inertia** (our choice, docs/MODELS.md, paper 001): the Aerosonde geometry and coefficients with
the mass scaled to 86.7 kg and the inertias by 6.42, so that level flight at V = 100 m/s, H = 3000 m (paper
001's V(0), P(0)) trims at alpha = 1.0 deg (the unscaled 13.5 kg Aerosonde would trim at -3.8 deg there).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from uavgym.validation import require_positive

GRAVITY = 9.81
"""g (m/s^2)."""

STATE_NAMES = ("p_n", "p_e", "p_d", "u", "v", "w", "phi", "theta", "psi", "p", "q", "r")
"""The twelve state entries, in order."""

MAX_AERO_ANGLE = np.deg2rad(30.0)
"""|alpha| or |beta| above this (rad) ends an episode: far past stall, the linear aerodynamics are void
(our choice)."""
MIN_AIRSPEED = 40.0
"""An airspeed below this (m/s) ends an episode (airspeed collapse; our choice, 0.4 V_trim)."""
MAX_RATE = 10.0
"""A body rate above this (rad/s) ends an episode as diverged (our choice)."""
MAX_BANK = np.deg2rad(90.0)
"""|mu| above this (rad) ends an episode: the aircraft has rolled past knife-edge (upset; our choice)."""


def isa_density(altitude: np.ndarray | float) -> np.ndarray | float:
    """ISA troposphere density (kg/m^3) at geometric altitude h (m), 0 <= h <= 11 km (ICAO Doc 7488):
    T = 288.15 - 0.0065 h K, rho = 1.225 (T / 288.15)^(g0 / (R lapse) - 1), g0 = 9.80665 m/s^2,
    R = 287.053 J/(kg K); 0.9093 kg/m^3 at 3000 m. Elementwise: a float or an array (and compiled for a
    float by :mod:`uavgym.kernels.fixed_wing_attitude`)."""
    temperature = 288.15 - 0.0065 * altitude
    exponent = 9.80665 / (287.053 * 0.0065) - 1.0
    return 1.225 * (temperature / 288.15) ** exponent


@dataclass(frozen=True)
class FixedWingParams:
    """Airframe, aerodynamics, actuator limits and trim condition (module docstring for the sources).

    :param mass: m (kg). Ours: 86.7 (trim alpha = 1 deg at 100 m/s, 3000 m; docs/MODELS.md, paper 001).
    :param inertia: (J_x, J_y, J_z, J_xz) (kg m^2). Ours: Aerosonde x 6.42.
    :param wing_area: S (m^2), Aerosonde 0.55
    :param span: b (m), Aerosonde 2.8956
    :param chord: c (m), Aerosonde 0.18994
    :param CL0, CL_alpha: lift coefficients (-, 1/rad), Aerosonde 0.28, 3.45
    :param CD0, oswald: polar C_D = C_D0 + C_L^2 / (pi e AR), Aerosonde 0.0437, 0.9
    :param CY_beta: side-force derivative (1/rad), Aerosonde -0.98
    :param Cm0, Cm_alpha, Cm_q: pitching moment, Aerosonde -0.02338, -0.38, -3.6
    :param Cl_beta, Cl_p, Cl_r: rolling moment, Aerosonde -0.12, -0.26, 0.14
    :param Cn_beta, Cn_p, Cn_r: yawing moment, Aerosonde 0.25, 0.022, -0.35
    :param moment_limit: input saturation u_bar_2 per axis (N m). Ours: 500 N m (the steady
        references need about 150 N m of roll, 15 of pitch and 320 of yaw moment)
    :param trim_airspeed: V_ref of the autothrottle and of :func:`trim` (m/s), paper 001: 100
    :param trim_altitude: altitude of :func:`trim` (m), paper 001: 3000
    :param throttle_gain: k_V of the autothrottle (1/s), ours 0.5
    :param thrust_to_weight: T_max / (m g), ours 0.5
    """

    mass: float = 86.7
    inertia: tuple[float, float, float, float] = (5.295, 7.290, 11.297, 0.773)
    wing_area: float = 0.55
    span: float = 2.8956
    chord: float = 0.18994
    CL0: float = 0.28
    CL_alpha: float = 3.45
    CD0: float = 0.0437
    oswald: float = 0.9
    CY_beta: float = -0.98
    Cm0: float = -0.02338
    Cm_alpha: float = -0.38
    Cm_q: float = -3.6
    Cl_beta: float = -0.12
    Cl_p: float = -0.26
    Cl_r: float = 0.14
    Cn_beta: float = 0.25
    Cn_p: float = 0.022
    Cn_r: float = -0.35
    moment_limit: tuple[float, float, float] = (500.0, 500.0, 500.0)
    trim_airspeed: float = 100.0
    trim_altitude: float = 3000.0
    throttle_gain: float = 0.5
    thrust_to_weight: float = 0.5

    def __post_init__(self) -> None:
        if len(self.inertia) != 4:
            raise ValueError(f"inertia must be (J_x, J_y, J_z, J_xz), got {self.inertia!r}")
        require_positive("mass (kg)", self.mass)
        require_positive("inertia J_x, J_y, J_z (kg m^2)", self.inertia[:3])
        jx, _, jz, jxz = self.inertia
        if not jx * jz - jxz**2 > 0:
            raise ValueError(f"inertia must be positive definite (J_x J_z > J_xz^2), got {self.inertia!r}")
        for name in ("wing_area", "span", "chord", "trim_airspeed", "throttle_gain", "thrust_to_weight", "oswald"):
            require_positive(name, getattr(self, name))
        if len(self.moment_limit) != 3:
            raise ValueError(f"moment_limit must have 3 entries (N m), got {self.moment_limit!r}")
        require_positive("moment_limit (N m)", self.moment_limit)
        if not (0.0 <= self.trim_altitude <= 11000.0):
            raise ValueError(f"trim_altitude must be in [0, 11000] m (ISA troposphere), got {self.trim_altitude!r}")

    @property
    def J(self) -> np.ndarray:
        """The inertia matrix (3, 3) (kg m^2), J_xy = J_yz = 0 (symmetric airframe)."""
        jx, jy, jz, jxz = self.inertia
        return np.array([[jx, 0.0, -jxz], [0.0, jy, 0.0], [-jxz, 0.0, jz]])

    @property
    def aspect_ratio(self) -> float:
        return self.span**2 / self.wing_area

    @property
    def thrust_max(self) -> float:
        return self.thrust_to_weight * self.mass * GRAVITY

    @property
    def input_limit(self) -> np.ndarray:
        return np.asarray(self.moment_limit, dtype=float)


def wind_to_body(alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """C_bw (N, 3, 3): body components of a wind-axis vector (Stevens et al., Sec. 2.3)."""
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    z = np.zeros_like(alpha)
    return np.stack([np.stack([ca * cb, -ca * sb, -sa], -1), np.stack([sb, cb, z], -1),
                     np.stack([sa * cb, -sa * sb, ca], -1)], -2)


class AirData(NamedTuple):
    """Air-relative quantities of N states, arrays of shape (N,)."""

    airspeed: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    mu: np.ndarray
    gamma: np.ndarray
    density: np.ndarray


# The functions written "elementwise" below are the one source of the plant's arithmetic: they take floats
# or equal-shaped arrays, so numpy runs them on whole batches here and numba compiles them for one copy in
# :mod:`uavgym.kernels.fixed_wing_attitude` (they call no other function of this module, and read the airframe from
# the flat arrays of :func:`aero_constants`).


def relative_wind(u: np.ndarray, v: np.ndarray, w: np.ndarray, gust_u: np.ndarray, gust_v: np.ndarray,
                  gust_w: np.ndarray) -> tuple[np.ndarray, ...]:
    """(V_a, alpha, beta, cos alpha, sin alpha, cos beta, sin beta) of the air-relative velocity
    [u_r, v_r, w_r] = [u, v, w] - w_gust (module docstring; Beard & McLain eq. 4.9): V_a = |.|,
    alpha = atan2(w_r, u_r), beta = asin(v_r / V_a), and the cosines and sines every function that takes them
    reads, as the ratios they equal (no trigonometric call): with h = sqrt(u_r^2 + w_r^2) = V_a cos(beta),
    cos alpha = u_r / h, sin alpha = w_r / h, cos beta = h / V_a, sin beta = v_r / V_a. Elementwise."""
    ur, vr, wr = u - gust_u, v - gust_v, w - gust_w
    va = np.sqrt(ur * ur + vr * vr + wr * wr)
    h = np.sqrt(ur * ur + wr * wr)
    alpha = np.arctan2(wr, ur)
    beta = np.arcsin(np.minimum(np.maximum(vr / va, -1.0), 1.0))
    return va, alpha, beta, ur / h, wr / h, h / va, vr / va


def wind_axis_angles(ca: np.ndarray, sa: np.ndarray, cb: np.ndarray, sb: np.ndarray, sf: np.ndarray,
                     cf: np.ndarray, st: np.ndarray, ct: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(mu, gamma) from the last column of C_wn = C_wb C_bn, C_wb = C_bw^T applied to the body components of
    the down axis, [-sin(theta), sin(phi) cos(theta), cos(phi) cos(theta)] (module docstring), for the cosines
    and sines of alpha and beta (:func:`relative_wind`) and the sines and cosines of phi and theta. Elementwise."""
    g0, g1, g2 = -st, sf * ct, cf * ct
    c02 = ca * cb * g0 + sb * g1 + sa * cb * g2
    c12 = -ca * sb * g0 + cb * g1 - sa * sb * g2
    c22 = -sa * g0 + ca * g2
    return np.arctan2(c12, c22), -np.arcsin(np.minimum(np.maximum(c02, -1.0), 1.0))


def wind_angle_rates(u_r, v_r, w_r, u_r_dot, v_r_dot, w_r_dot, airspeed, ca, sa, cb, sb, sf, cf, st, ct, phi_dot,
                     theta_dot):
    """(alpha_dot, beta_dot, mu_dot) (rad/s): the time derivatives of :func:`relative_wind`'s alpha and beta and of
    :func:`wind_axis_angles`' mu, by the chain rule, for the air-relative velocity [u_r, v_r, w_r] (m/s), its
    rate (m/s^2), V_a and the cosines and sines of alpha and beta, the sines and cosines of the Euler angles phi
    and theta and their rates:

        alpha_dot = (u_r w_r' - w_r u_r') / h^2,   beta_dot = (v_r' h^2 - v_r (u_r u_r' + w_r w_r')) / (V_a^2 h),
        mu_dot = (c22 c12' - c12 c22') / (c12^2 + c22^2)

    with h = sqrt(u_r^2 + w_r^2) = V_a cos(beta), c12, c22 the entries of C_wn that :func:`wind_axis_angles`
    takes mu from, and c12', c22' their derivatives through alpha_dot, beta_dot, phi_dot, theta_dot.
    Elementwise."""
    h = airspeed * cb
    alpha_dot = (u_r * w_r_dot - w_r * u_r_dot) / (h * h)
    beta_dot = (v_r_dot * h * h - v_r * (u_r * u_r_dot + w_r * w_r_dot)) / (airspeed * airspeed * h)
    g0, g1, g2 = -st, sf * ct, cf * ct
    g0_dot = -ct * theta_dot
    g1_dot = cf * ct * phi_dot - sf * st * theta_dot
    g2_dot = -sf * ct * phi_dot - cf * st * theta_dot
    ca_dot, sa_dot, cb_dot, sb_dot = -sa * alpha_dot, ca * alpha_dot, -sb * beta_dot, cb * beta_dot
    c12 = -ca * sb * g0 + cb * g1 - sa * sb * g2
    c22 = -sa * g0 + ca * g2
    c12_dot = (-(ca_dot * sb + ca * sb_dot) * g0 - ca * sb * g0_dot + cb_dot * g1 + cb * g1_dot
               - (sa_dot * sb + sa * sb_dot) * g2 - sa * sb * g2_dot)
    c22_dot = -(sa_dot * g0 + sa * g0_dot) + (ca_dot * g2 + ca * g2_dot)
    return alpha_dot, beta_dot, (c22 * c12_dot - c12 * c22_dot) / (c12 * c12 + c22 * c22)


def throttle(airspeed: np.ndarray, K: np.ndarray) -> np.ndarray:
    """The autothrottle T = clip(T_trim + m k_V (V_ref - V_a), 0, T_max) (N) (our choice, module docstring)
    with ``K`` = :func:`throttle_constants` (T_trim, m, k_V, V_ref, T_max). Elementwise."""
    return np.minimum(np.maximum(K[0] + K[1] * K[2] * (K[3] - airspeed), 0.0), K[4])


def rates(u, v, w, phi, theta, psi, p, q, r, moment_l, moment_m, moment_n, d2_p, d2_q, d2_r, airspeed, alpha,
          beta, ca, sa, cb, sb, thrust, density, P, Ji):
    """x_dot (12 values) of the 6-DOF model (module docstring) for the body velocity ``u, v, w`` (m/s), Euler
    angles (rad), body rates ``p, q, r`` (rad/s), the applied control moments (N m), d2 (rad/s^2), the air
    data (:func:`relative_wind`: V_a, alpha, beta and their cosines and sines), the thrust (N), the density
    (kg/m^3), ``P`` = :func:`aero_constants` and ``Ji`` = J^-1. The rotations are written out (C_bw of [-D, Y, -L], the last row of C_nb for gravity,
    C_nb for the position rate) rather than built as matrices. Elementwise."""
    mass, S, b, c = P[0], P[1], P[2], P[3]
    va = airspeed
    qs = 0.5 * density * va**2 * S
    CL = P[4] + P[5] * alpha
    D = qs * (P[6] + CL**2 / P[7])
    Y = qs * P[8] * beta
    L = qs * CL
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    mg = mass * GRAVITY
    # F_b = C_bw [-D, Y, -L] + [T, 0, 0] + C_bn [0, 0, m g]
    fx = -ca * cb * D - ca * sb * Y + sa * L + thrust - mg * st
    fy = -sb * D + cb * Y + mg * sf * ct
    fz = -sa * cb * D - sa * sb * Y - ca * L + mg * cf * ct
    hb, hc = b / (2.0 * va), c / (2.0 * va)
    la = qs * b * (P[12] * beta + P[13] * hb * p + P[14] * hb * r)
    ma = qs * c * (P[9] + P[10] * alpha + P[11] * hc * q)
    na = qs * b * (P[15] * beta + P[16] * hb * p + P[17] * hb * r)
    jx, jy, jz, jxz = P[18], P[19], P[20], P[21]
    hx, hy, hz = jx * p - jxz * r, jy * q, jz * r - jxz * p  # J omega
    mx = la + moment_l - (q * hz - r * hy)  # M - omega x J omega
    my = ma + moment_m - (r * hx - p * hz)
    mz = na + moment_n - (p * hy - q * hx)
    tt = st / ct
    return (
        ct * cp * u + (sf * st * cp - cf * sp) * v + (cf * st * cp + sf * sp) * w,
        ct * sp * u + (sf * st * sp + cf * cp) * v + (cf * st * sp - sf * cp) * w,
        -st * u + sf * ct * v + cf * ct * w,
        r * v - q * w + fx / mass,
        p * w - r * u + fy / mass,
        q * u - p * v + fz / mass,
        p + tt * (q * sf + r * cf),
        q * cf - r * sf,
        (q * sf + r * cf) / ct,
        Ji[0, 0] * mx + Ji[0, 2] * mz + d2_p,
        Ji[1, 1] * my + d2_q,
        Ji[2, 0] * mx + Ji[2, 2] * mz + d2_r,
    )


@lru_cache(maxsize=32)
def aero_constants(params: FixedWingParams) -> np.ndarray:
    """The airframe as the flat array :func:`rates` reads, cached per params (do not write to it): m, S, b,
    c, C_L0, C_La, C_D0, pi e AR, C_Yb, C_m0, C_ma, C_mq, C_lb, C_lp, C_lr, C_nb, C_np, C_nr, J_x, J_y, J_z,
    J_xz."""
    p = params
    return np.array([
        p.mass, p.wing_area, p.span, p.chord, p.CL0, p.CL_alpha, p.CD0, np.pi * p.oswald * p.aspect_ratio,
        p.CY_beta, p.Cm0, p.Cm_alpha, p.Cm_q, p.Cl_beta, p.Cl_p, p.Cl_r, p.Cn_beta, p.Cn_p, p.Cn_r, *p.inertia,
    ])


@lru_cache(maxsize=32)
def throttle_constants(params: FixedWingParams) -> np.ndarray:
    """(T_trim, m, k_V, V_ref, T_max) of :func:`throttle`, T_trim from :func:`trim`; cached per params."""
    return np.array([trim(params).thrust, params.mass, params.throttle_gain, params.trim_airspeed,
                     params.thrust_max])


def air_data(x: np.ndarray, gust: np.ndarray) -> AirData:
    """V_a, alpha, beta, mu, gamma (air-relative, module docstring) and rho of states (N, 12) in gusts (N, 3)
    (:func:`relative_wind`, :func:`wind_axis_angles`, :func:`isa_density`)."""
    va, alpha, beta, ca, sa, cb, sb = relative_wind(x[:, 3], x[:, 4], x[:, 5], gust[:, 0], gust[:, 1], gust[:, 2])
    phi, theta = x[:, 6], x[:, 7]
    mu, gamma = wind_axis_angles(ca, sa, cb, sb, np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta))
    return AirData(va, alpha, beta, mu, gamma, isa_density(-x[:, 2]))


def attitude(x: np.ndarray, gust: np.ndarray) -> np.ndarray:
    """chi1 = [alpha, beta, mu] (N, 3) (rad) of states (N, 12) in gusts (N, 3)."""
    a = air_data(x, gust)
    return np.stack([a.alpha, a.beta, a.mu], axis=1)


def autothrottle(airspeed: np.ndarray, params: FixedWingParams) -> np.ndarray:
    """:func:`throttle` of ``params`` (N)."""
    return throttle(airspeed, throttle_constants(params))


@lru_cache(maxsize=32)
def inverse_inertia(params: FixedWingParams) -> np.ndarray:
    """J^-1 (3, 3), cached per params."""
    return np.linalg.inv(params.J)


def derivatives(x: np.ndarray, moment: np.ndarray, gust: np.ndarray, d2: np.ndarray, params: FixedWingParams,
                thrust: np.ndarray | None = None) -> np.ndarray:
    """x_dot (N, 12) of the 6-DOF model (module docstring, :func:`rates`), batch-first;
    ``tests/test_fixed_wing_attitude.py`` checks it against the wind-axis model.

    :param x: states (N, 12)
    :param moment: applied (saturated) control moments [L_c, M_c, N_c] (N, 3) (N m)
    :param gust: gust velocity in body axes (N, 3) (m/s)
    :param d2: additive angular-acceleration disturbance (N, 3) (rad/s^2)
    :param params: airframe
    :param thrust: thrust (N,) (N); None = the autothrottle's (:func:`autothrottle`)
    """
    va, alpha, beta, ca, sa, cb, sb = relative_wind(x[:, 3], x[:, 4], x[:, 5], gust[:, 0], gust[:, 1], gust[:, 2])
    T = autothrottle(va, params) if thrust is None else thrust
    return np.stack(rates(*x[:, 3:12].T, *moment.T, *d2.T, va, alpha, beta, ca, sa, cb, sb, T, isa_density(-x[:, 2]),
                          aero_constants(params), inverse_inertia(params)), axis=1)


def state_from_wind_angles(alpha: np.ndarray, beta: np.ndarray, mu: np.ndarray, airspeed: float,
                           altitude: float, gamma: float = 0.0) -> np.ndarray:
    """States (N, 12) in still air with the given wind-axis angles, heading chi = 0, zero body rates, at the
    origin of (p_n, p_e) and at ``altitude`` (m): C_nb = (R_x(mu) R_y(gamma))^T C_wb^T, body velocity
    V [ca cb, sb, sa cb]."""
    alpha, beta, mu = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (alpha, beta, mu))
    n = alpha.shape[0]
    cm, sm, cg, sg = np.cos(mu), np.sin(mu), np.cos(gamma), np.sin(gamma)
    z, o = np.zeros(n), np.ones(n)
    rx = np.stack([np.stack([o, z, z], -1), np.stack([z, cm, sm], -1), np.stack([z, -sm, cm], -1)], -2)
    ry = np.array([[cg, 0.0, -sg], [0.0, 1.0, 0.0], [sg, 0.0, cg]])
    C_wn = np.einsum("nij,jk->nik", rx, ry)
    C_bn = np.einsum("nij,njk->nik", wind_to_body(alpha, beta), C_wn)
    x = np.zeros((n, 12))
    x[:, 2] = -altitude
    x[:, 3:6] = airspeed * np.stack([np.cos(alpha) * np.cos(beta), np.sin(beta), np.sin(alpha) * np.cos(beta)], 1)
    x[:, 6] = np.arctan2(C_bn[:, 1, 2], C_bn[:, 2, 2])
    x[:, 7] = -np.arcsin(np.clip(C_bn[:, 0, 2], -1.0, 1.0))
    x[:, 8] = np.arctan2(C_bn[:, 0, 1], C_bn[:, 0, 0])
    return x


class Trim(NamedTuple):
    """Wings-level, level-flight trim at (V_ref, H): the state, alpha (rad), thrust (N), control moment (N m)."""

    state: np.ndarray
    alpha: float
    thrust: float
    moment: np.ndarray


@lru_cache(maxsize=32)
def trim(params: FixedWingParams) -> Trim:
    """Level, wings-level flight (beta = mu = gamma = 0, zero rates) at ``trim_airspeed`` and ``trim_altitude``:
    Newton's method on (alpha, T, M_c) for u_dot = w_dot = q_dot = 0 of :func:`derivatives` (the other
    accelerations vanish by symmetry). Cached per params."""
    V, H = params.trim_airspeed, params.trim_altitude
    zeros = np.zeros((1, 3))

    def residual(z: np.ndarray) -> np.ndarray:
        x = state_from_wind_angles(z[0], 0.0, 0.0, V, H)
        xd = derivatives(x, np.array([[0.0, z[2], 0.0]]), zeros, zeros, params, thrust=np.array([z[1]]))
        return np.array([xd[0, 3], xd[0, 5], xd[0, 10]])

    z = np.array([0.0, 0.05 * params.mass * GRAVITY, 0.0])
    for _ in range(50):
        r = residual(z)
        if np.max(np.abs(r)) < 1e-12:
            break
        jac = np.empty((3, 3))
        for k, h in enumerate((1e-7, 1e-5, 1e-5)):
            dz = np.zeros(3)
            dz[k] = h
            jac[:, k] = (residual(z + dz) - residual(z - dz)) / (2.0 * h)
        z = z - np.linalg.solve(jac, r)
    else:
        raise RuntimeError(f"trim did not converge for {params!r}")
    state = state_from_wind_angles(z[0], 0.0, 0.0, V, H)[0]
    return Trim(state, float(z[0]), float(z[1]), np.array([0.0, z[2], 0.0]))
