"""Quadrotor 6-DOF Newton-Euler model with lumped disturbances (paper 003, model section).

With the paper's second derivatives read where the print has first ones (a corrected typo; docs/MODELS.md,
paper 003):

    x_ddot     = U1 / m (c_phi s_theta c_psi + s_phi s_psi) + d1
    y_ddot     = U1 / m (c_phi s_theta s_psi - s_phi c_psi) + d2
    z_ddot     = U1 / m (c_phi c_theta) - g + d3
    phi_ddot   = U2 / I_x + (I_y - I_z) / I_x theta_dot psi_dot + d4
    theta_ddot = U3 / I_y + (I_z - I_x) / I_y phi_dot psi_dot + d5
    psi_ddot   = U4 / I_z + (I_x - I_y) / I_z phi_dot theta_dot + d6

and the rotor mapping (paper 003, same section)

    U1 = F1 + F2 + F3 + F4,  U2 = (F4 - F2) L,  U3 = (F3 - F1) L,  U4 = (F1 + F3 - F2 - F4) L_tau.

The angular channels are written, as in the paper, directly in Euler-angle accelerations (the usual
small-angle Newton-Euler simplification of Bouabdallah & Siegwart, ICRA 2005). d1..d3 are accelerations
(m/s^2), d4..d6 angular accelerations (rad/s^2).

State layout ``x = [x, y, z, phi, theta, psi, x_dot, y_dot, z_dot, phi_dot, theta_dot, psi_dot]``
(m, rad, m/s, rad/s); input ``U = [U1, U2, U3, U4]`` (N, N m, N m, N m). z points up (gravity is -g).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgym.validation import require_positive

STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi", "x_dot", "y_dot", "z_dot", "phi_dot", "theta_dot", "psi_dot")
"""Names of the twelve state entries, in order."""

MAX_TILT = 1.2
"""|phi| or |theta| above this (rad, ~69 deg) ends an episode (our choice, as for the attitude plant)."""

MAX_RATE = 50.0
"""An Euler-angle rate above this (rad/s) ends an episode as diverged (our choice)."""

MAX_POSITION_ERROR = 20.0
"""A distance from the reference position above this (m) ends an episode (our choice: 3.7 times the
paper's largest initial error of 5.4 m)."""


@dataclass(frozen=True)
class QuadrotorParams:
    """Physical parameters of the 6-DOF quadrotor.

    :param mass: m (kg). Paper 003: 2 kg.
    :param arm_length: L (m). Paper 003: 0.2 m.
    :param gravity: g (m/s^2). Paper 003: 9.8.
    :param inertia: [I_x, I_y, I_z] (kg m^2). Paper 003: 0.0021, 0.0036, 0.0021 (as printed, although
        I_z < I_y is unusual for a quadrotor).
    :param drag_coefficient: L_tau (m), the rotor drag-torque-to-thrust ratio of U4. **Our choice**: the
        paper names L_tau but gives no value; 0.0245 m is k_M / k_F of the AscTec Hummingbird
        (k_F = 6.11e-8 N/rpm^2, k_M = 1.5e-9 N m/rpm^2; Michael, Mellinger, Lindsey, Kumar, "The GRASP
        multiple micro-UAV testbed", IEEE Robot. Autom. Mag. 17(3), 2010), inside the 0.01-0.03 m range
        of small-propeller data (the reconstruction of docs/MODELS.md, paper 003, proposes 0.01 m).
    :param thrust_max: upper thrust limit per rotor (N). **Our choice**: 10 N (~1.02 kgf), i.e. a total
        thrust of 2.04 times the 19.6 N weight: the usual >= 2:1 thrust-to-weight design rule (hover near
        half throttle; Quan, *Introduction to Multicopter Design and Control*, Springer 2017, ch. 3), and
        what 2212-2216-class motors with 10-inch propellers on 3S-4S give per motor in manufacturers'
        thrust tables (0.8-1.2 kgf). Hover needs 4.9 N per rotor; the paper's trajectory (4 m/s^2 of
        centripetal acceleration) and disturbance (~1 m/s^2) need about 6 N.
    :param thrust_min: lower thrust limit per rotor (N): 0, rotors do not reverse (our choice).
    """

    mass: float = 2.0
    arm_length: float = 0.2
    gravity: float = 9.8
    inertia: tuple[float, float, float] = (0.0021, 0.0036, 0.0021)
    drag_coefficient: float = 0.0245
    thrust_max: float = 10.0
    thrust_min: float = 0.0

    def __post_init__(self) -> None:
        if len(self.inertia) != 3:
            raise ValueError(f"inertia must have 3 entries [I_x, I_y, I_z], got {self.inertia!r}")
        require_positive("mass (kg)", self.mass)
        require_positive("arm_length (m)", self.arm_length)
        require_positive("gravity (m/s^2)", self.gravity)
        require_positive("inertia (kg m^2)", self.inertia)
        require_positive("drag_coefficient L_tau (m)", self.drag_coefficient)
        require_positive("thrust_max (N)", self.thrust_max)
        if not (np.isfinite(self.thrust_min) and 0.0 <= self.thrust_min < self.thrust_max):
            raise ValueError(
                f"thrust_min must be finite with 0 <= thrust_min < thrust_max = {self.thrust_max!r}, "
                f"got {self.thrust_min!r}"
            )

    @property
    def J(self) -> np.ndarray:
        """[I_x, I_y, I_z], shape (3,)."""
        return np.asarray(self.inertia, dtype=float)

    @property
    def hover_thrust(self) -> float:
        """Per-rotor thrust that balances gravity, m g / 4 (N)."""
        return self.mass * self.gravity / 4.0

    def mixer(self) -> np.ndarray:
        """M with U = M F (paper 003's rotor mapping), shape (4, 4)."""
        return mixer_matrix(self.arm_length, self.drag_coefficient)


def mixer_matrix(arm_length: float, drag_coefficient: float) -> np.ndarray:
    """M of U = M F, F = [F1, F2, F3, F4] (N): rows U1..U4 of paper 003's rotor mapping."""
    L, Lt = float(arm_length), float(drag_coefficient)
    return np.array(
        [
            [1.0, 1.0, 1.0, 1.0],
            [0.0, -L, 0.0, L],
            [-L, 0.0, L, 0.0],
            [Lt, -Lt, Lt, -Lt],
        ]
    )


def thrusts_to_inputs(F: np.ndarray, arm_length: float, drag_coefficient: float) -> np.ndarray:
    """U1..U4 (N, 4) from rotor thrusts F1..F4 (N, 4) (paper 003's mapping; elementwise, so each row's
    result does not depend on the batch size, unlike a BLAS matrix product)."""
    F = np.asarray(F, dtype=float)
    L, Lt = float(arm_length), float(drag_coefficient)
    F1, F2, F3, F4 = F[..., 0], F[..., 1], F[..., 2], F[..., 3]
    return np.stack([F1 + F2 + F3 + F4, (F4 - F2) * L, (F3 - F1) * L, (F1 + F3 - F2 - F4) * Lt], axis=-1)


def inputs_to_thrusts(U: np.ndarray, arm_length: float, drag_coefficient: float) -> np.ndarray:
    """F1..F4 (N, 4) from U1..U4 (N, 4), the exact inverse of :func:`thrusts_to_inputs`:

        F1 = U1/4 - U3/(2L) + U4/(4 L_tau),  F2 = U1/4 - U2/(2L) - U4/(4 L_tau),
        F3 = U1/4 + U3/(2L) + U4/(4 L_tau),  F4 = U1/4 + U2/(2L) - U4/(4 L_tau).
    """
    U = np.asarray(U, dtype=float)
    L, Lt = float(arm_length), float(drag_coefficient)
    U1, U2, U3, U4 = U[..., 0] / 4.0, U[..., 1] / (2.0 * L), U[..., 2] / (2.0 * L), U[..., 3] / (4.0 * Lt)
    return np.stack([U1 - U3 + U4, U1 - U2 - U4, U1 + U3 + U4, U1 + U2 - U4], axis=-1)


def thrust_direction(attitude: np.ndarray) -> np.ndarray:
    """The body z axis in the world frame, (N, 3), for Z-Y-X Euler angles (N, 3): the brackets of the
    paper's translational equations, [c_phi s_theta c_psi + s_phi s_psi, c_phi s_theta s_psi - s_phi c_psi,
    c_phi c_theta]."""
    c, s = np.cos(attitude), np.sin(attitude)
    cp, ct, cy = c[:, 0], c[:, 1], c[:, 2]
    sp, st, sy = s[:, 0], s[:, 1], s[:, 2]
    out = np.empty_like(attitude)
    out[:, 0] = cp * st * cy + sp * sy
    out[:, 1] = cp * st * sy - sp * cy
    out[:, 2] = cp * ct
    return out


def gyroscopic_terms(rates: np.ndarray, J: np.ndarray) -> np.ndarray:
    """[(I_y - I_z)/I_x theta_dot psi_dot, (I_z - I_x)/I_y phi_dot psi_dot, (I_x - I_y)/I_z phi_dot theta_dot],
    (N, 3), for Euler rates (N, 3) and inertia diagonals J of shape (3,) or (N, 3)."""
    J = np.asarray(J, dtype=float)
    Ix, Iy, Iz = J[..., 0], J[..., 1], J[..., 2]
    p, q, r = rates[:, 0], rates[:, 1], rates[:, 2]
    out = np.empty_like(rates)
    out[:, 0] = (Iy - Iz) / Ix * q * r
    out[:, 1] = (Iz - Ix) / Iy * p * r
    out[:, 2] = (Ix - Iy) / Iz * p * q
    return out


def accelerations(x: np.ndarray, u: np.ndarray, mass: np.ndarray | float, J: np.ndarray,
                  gravity: float) -> np.ndarray:
    """The model's accelerations without disturbance, (N, 6): [x, y, z, phi, theta, psi] second derivatives.

    :param x: states (N, 12)
    :param u: body inputs U1..U4 (N, 4)
    :param mass: m (kg), scalar or (N,)
    :param J: inertia diagonals, (3,) or (N, 3)
    :param gravity: g (m/s^2)
    """
    m = np.reshape(np.asarray(mass, dtype=float), (-1, 1)) if np.ndim(mass) else float(mass)
    out = np.empty((x.shape[0], 6))
    out[:, :3] = u[:, :1] / m * thrust_direction(x[:, 3:6])
    out[:, 2] -= gravity
    out[:, 3:] = u[:, 1:] / J + gyroscopic_terms(x[:, 9:12], J)
    return out


def derivatives(x: np.ndarray, u: np.ndarray, w: np.ndarray, mass: np.ndarray | float, J: np.ndarray,
                gravity: float) -> np.ndarray:
    """x_dot of the 6-DOF plant, batch-first (equations in the module docstring).

    :param x: states (N, 12)
    :param u: applied body inputs U1..U4 (N, 4), from the saturated rotor thrusts
    :param w: lumped disturbances d1..d6 (N, 6): m/s^2 for d1..d3, rad/s^2 for d4..d6
    :param mass: m (kg), scalar or one per copy (N,)
    :param J: inertia diagonals, (3,) or (N, 3)
    :param gravity: g (m/s^2)
    """
    out = np.empty_like(x)
    out[:, :6] = x[:, 6:12]
    out[:, 6:] = accelerations(x, u, mass, J, gravity) + w
    return out
