"""The controllers' nominal attitude model of paper 001: chi1_dot = f1 + g1 chi2, chi2_dot = f2 + g2 tau.

Separate from the 6-DOF plant (:mod:`uavgym.plants.fixed_wing_attitude`), which integrates body axes and only
*computes* chi1 = [alpha, beta, mu]; ``tests/test_fixed_wing_attitude.py`` checks these closed forms against the
plant's rates on random states.

Wind-axis force equations (flat Earth, thrust along body x; Stevens, Lewis & Johnson, 3rd ed., Sec. 2.4 and
2.5; docs/MODELS.md, paper 001), with the lift L, wind-axis side force Y, thrust T, flight-path angle gamma:

    alpha_dot = q - tan(b)(p ca + r sa) + (-L - T sa + m g cg cm) / (m V cb)
    beta_dot  = p sa - r ca + (Y - T ca sb + m g cg sm) / (m V)
    mu_dot    = (p ca + r sa) / cb
                + [(L + T sa)(tan(g) sm + tan(b)) + Y tan(g) cm - T ca sb tan(g) cm - m g cg cm tan(b)] / (m V)

(ca = cos alpha, sm = sin mu, ...). Derived here from the wind-frame rates: p_w = (p ca + r sa)/cb -
alpha_dot_F sb (alpha_dot_F the force part of alpha_dot), q_w = -F_zw/(m V), r_w = F_yw/(m V) and
mu_dot = p_w + tan(gamma)(q_w sm + r_w cm). With Y the wind-axis side force there is no -D sin(beta) term
and no cos(beta) on Y (a "Y cos beta" term belongs to the body-axis side force: Y_body cos beta).
So

    g1 = [[-tb ca, 1, -tb sa], [sa, 0, -ca], [ca / cb, 0, sa / cb]],

and with the Stevens-Lewis constants c1..c9 of J (:func:`inertia_constants`)

    f2 = [(c1 r + c2 p) q + c3 L_a + c4 N_a,  c5 p r - c6 (p^2 - r^2) + c7 M_a,  (c8 p - c2 r) q + c4 L_a + c9 N_a]
    g2 = [[c3, 0, c4], [0, c7, 0], [c4, 0, c9]]  (= J^-1),

L_a, M_a, N_a the aerodynamic moments without the control (:mod:`uavgym.plants.fixed_wing_attitude`). The
controllers evaluate f1 and f2 at the nominal airspeed, density, thrust and gamma = 0 (they measure none
of them); what that leaves out is part of the lumped disturbances d1, d2 the observers estimate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgym.plants.fixed_wing_attitude import GRAVITY, FixedWingParams, aero_constants, isa_density, trim


def inertia_constants(params: FixedWingParams) -> np.ndarray:
    """c1..c9 (Stevens et al., eq. 1.7-21c), shape (9,)."""
    jx, jy, jz, jxz = params.inertia
    G = jx * jz - jxz**2
    return np.array([
        ((jy - jz) * jz - jxz**2) / G, (jx - jy + jz) * jxz / G, jz / G, jxz / G,
        (jz - jx) / jy, jxz / jy, 1.0 / jy, ((jx - jy) * jx + jxz**2) / G, jx / G,
    ])


# g1_terms, f1_terms, aero_moment_terms and f2_terms are elementwise (floats or equal-shaped arrays): numpy
# runs them on batches here, and :mod:`uavgym.kernels.fixed_wing_attitude` compiles the same functions for one copy
# (the lumped disturbances of the env's truth), as :mod:`uavgym.plants.fixed_wing_attitude` does for the plant.


def g1_terms(alpha, beta):
    """The entries of g1 that depend on chi1 (module docstring): (g1_00, g1_02, g1_10, g1_12, g1_20, g1_22);
    g1_01 = 1, g1_11 = g1_21 = 0. Elementwise."""
    ca, sa, cb, tb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.tan(beta)
    return -tb * ca, -tb * sa, sa, -ca, ca / cb, sa / cb


def g1(chi1: np.ndarray) -> np.ndarray:
    """g1(chi1) (N, 3, 3) (module docstring)."""
    g00, g02, g10, g12, g20, g22 = g1_terms(chi1[:, 0], chi1[:, 1])
    z, o = np.zeros_like(g00), np.ones_like(g00)
    return np.stack([np.stack([g00, o, g02], -1), np.stack([g10, z, g12], -1), np.stack([g20, z, g22], -1)], -2)


def f1_terms(alpha, beta, mu, airspeed, density, thrust, gamma, P):
    """f1 (3 values, rad/s) (module docstring) with ``P`` = :func:`uavgym.plants.fixed_wing_attitude.aero_constants`.
    Elementwise."""
    a, b = alpha, beta
    ca, sa, cb, sb, tb = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.tan(b)
    cm, sm = np.cos(mu), np.sin(mu)
    cg, tg = np.cos(gamma), np.tan(gamma)
    qs = 0.5 * density * airspeed**2 * P[1]
    L = qs * (P[4] + P[5] * a)
    Y = qs * P[8] * b
    T = thrust
    mg, mV = P[0] * GRAVITY, P[0] * airspeed
    return (
        (-L - T * sa + mg * cg * cm) / (mV * cb),
        (Y - T * ca * sb + mg * cg * sm) / mV,
        ((L + T * sa) * (tg * sm + tb) + Y * tg * cm - T * ca * sb * tg * cm - mg * cg * cm * tb) / mV,
    )


def f1(chi1: np.ndarray, airspeed: np.ndarray | float, density: np.ndarray | float, thrust: np.ndarray | float,
       gamma: np.ndarray | float, params: FixedWingParams) -> np.ndarray:
    """f1 (N, 3) (rad/s) (:func:`f1_terms`) at the given airspeed (m/s), density (kg/m^3), thrust (N) and
    flight-path angle (rad)."""
    return np.stack(f1_terms(chi1[:, 0], chi1[:, 1], chi1[:, 2], airspeed, density, thrust, gamma,
                             aero_constants(params)), axis=1)


def aero_moment_terms(alpha, beta, p, q, r, airspeed, density, P):
    """[L_a, M_a, N_a] (N m): the aerodynamic moments without the control, ``P`` as :func:`f1_terms`.
    Elementwise."""
    a, b = alpha, beta
    qs = 0.5 * density * airspeed**2 * P[1]
    hb, hc = P[2] / (2.0 * airspeed), P[3] / (2.0 * airspeed)
    return (
        qs * P[2] * (P[12] * b + P[13] * hb * p + P[14] * hb * r),
        qs * P[3] * (P[9] + P[10] * a + P[11] * hc * q),
        qs * P[2] * (P[15] * b + P[16] * hb * p + P[17] * hb * r),
    )


def aero_moments(chi1: np.ndarray, chi2: np.ndarray, airspeed: np.ndarray | float, density: np.ndarray | float,
                 params: FixedWingParams) -> np.ndarray:
    """[L_a, M_a, N_a] (N, 3) (N m) (:func:`aero_moment_terms`)."""
    return np.stack(aero_moment_terms(chi1[:, 0], chi1[:, 1], *chi2.T, airspeed, density, aero_constants(params)),
                    axis=1)


def f2_terms(p, q, r, La, Ma, Na, C):
    """f2 (3 values, rad/s^2) (module docstring) from the rates, the aerodynamic moments and ``C`` =
    :func:`inertia_constants`. Elementwise."""
    return ((C[0] * r + C[1] * p) * q + C[2] * La + C[3] * Na,
            C[4] * p * r - C[5] * (p**2 - r**2) + C[6] * Ma,
            (C[7] * p - C[1] * r) * q + C[3] * La + C[8] * Na)


def f2(chi1: np.ndarray, chi2: np.ndarray, airspeed: np.ndarray | float, density: np.ndarray | float,
       params: FixedWingParams) -> np.ndarray:
    """f2 (N, 3) (rad/s^2) (:func:`f2_terms`)."""
    La, Ma, Na = aero_moments(chi1, chi2, airspeed, density, params).T
    return np.stack(f2_terms(*chi2.T, La, Ma, Na, inertia_constants(params)), axis=1)


def g2(params: FixedWingParams) -> np.ndarray:
    """g2 (3, 3) = J^-1 written with c3, c4, c7, c9."""
    c = inertia_constants(params)
    return np.array([[c[2], 0.0, c[3]], [0.0, c[6], 0.0], [c[3], 0.0, c[8]]])


@dataclass(frozen=True)
class FixedWingModel:
    """What a controller of ``FixedWingAttitude`` is told (``ControlSpec.model``): the nominal airframe and
    the operating point it evaluates f1, f2 at, and the output-saturation limits of its attitude sensors.

    :param params: nominal airframe
    :param airspeed: V_0 (m/s)
    :param density: rho at the nominal altitude (kg/m^3)
    :param thrust: T_0, the trim thrust (N)
    :param output_limit: u_bar_1 per attitude channel (rad), or None (no output saturation)
    """

    params: FixedWingParams
    airspeed: float
    density: float
    thrust: float
    output_limit: tuple[float, float, float] | None

    @classmethod
    def nominal(cls, params: FixedWingParams, output_limit: tuple[float, float, float] | None) -> "FixedWingModel":
        """The model at the trim condition of ``params``."""
        return cls(params, params.trim_airspeed, float(isa_density(params.trim_altitude)), trim(params).thrust,
                   output_limit)

    def f1(self, chi1: np.ndarray) -> np.ndarray:
        """f1 at the nominal point (gamma = 0)."""
        return f1(chi1, self.airspeed, self.density, self.thrust, 0.0, self.params)

    def f2(self, chi1: np.ndarray, chi2: np.ndarray) -> np.ndarray:
        """f2 at the nominal point."""
        return f2(chi1, chi2, self.airspeed, self.density, self.params)

    def g2(self) -> np.ndarray:
        return g2(self.params)
