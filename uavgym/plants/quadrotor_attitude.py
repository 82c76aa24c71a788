"""Quadrotor attitude dynamics with Euler angles and body rates (paper 000, Sec. "System Description").

    Theta_dot = W(Theta) omega
    J omega_dot = -omega x (J omega) + sat(tau) + d_tau

State layout ``x = [phi, theta, psi, p, q, r]`` (rad, rad/s), input ``tau`` (N m, already saturated by the
env), disturbance ``d_tau`` (N m). W is the standard roll-pitch-yaw (Z-Y-X) rate matrix
(Beard & McLain, *Small Unmanned Aircraft*, 2012, eq. 3.2):

    W = [[1, s_phi t_theta, c_phi t_theta],
         [0, c_phi,         -s_phi       ],
         [0, s_phi / c_theta, c_phi / c_theta]]

It is singular at theta = +-pi/2; the env ends an episode well before that (see ``MAX_TILT``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgym.validation import require_positive

STATE_NAMES = ("phi", "theta", "psi", "p", "q", "r")
"""Names of the six state entries, in order."""

MAX_TILT = 1.2
"""|phi| or |theta| above this (rad, ~69 deg) ends an episode: the Euler model nears its singularity."""

MAX_RATE = 30.0
"""|p|, |q| or |r| above this (rad/s) ends an episode as diverged."""


@dataclass(frozen=True)
class AttitudeParams:
    """Physical parameters of the attitude plant.

    :param inertia: principal moments of inertia [J_xx, J_yy, J_zz] (kg m^2). Default: paper 000, Sec.
        "Simulation": 0.021029, 0.021633, 0.039424.
    :param torque_limit: input saturation level tau_bar per axis (N m). **Our choice** (the paper gives no
        value): 0.8 N m. It clips the comparison method's initial transient (which asks for ~1.0 N m
        in roll and ~1.1 N m in yaw from the paper's initial-error scenario) and leaves 0.3 N m of
        authority above the paper's largest disturbance (0.5 N m), so the disturbance can be rejected.
    """

    inertia: tuple[float, float, float] = (0.021029, 0.021633, 0.039424)
    torque_limit: float = 0.8

    def __post_init__(self) -> None:
        if len(self.inertia) != 3:
            raise ValueError(f"inertia must have 3 entries [J_xx, J_yy, J_zz], got {self.inertia!r}")
        require_positive("inertia (kg m^2)", self.inertia)
        require_positive("torque_limit (N m)", self.torque_limit)

    @property
    def J(self) -> np.ndarray:
        """Diagonal of the inertia matrix, shape (3,)."""
        return np.asarray(self.inertia, dtype=float)


def euler_rate_matrix(attitude: np.ndarray) -> np.ndarray:
    """W(Theta) of shape (N, 3, 3) for attitudes of shape (N, 3) (Z-Y-X Euler angles, rad)."""
    phi, theta = attitude[:, 0], attitude[:, 1]
    sp, cp = np.sin(phi), np.cos(phi)
    ct, tt = np.cos(theta), np.tan(theta)
    W = np.zeros(attitude.shape[:-1] + (3, 3))
    W[:, 0, 0] = 1.0
    W[:, 0, 1] = sp * tt
    W[:, 0, 2] = cp * tt
    W[:, 1, 1] = cp
    W[:, 1, 2] = -sp
    W[:, 2, 1] = sp / ct
    W[:, 2, 2] = cp / ct
    return W


def euler_rate_matrix_inverse(attitude: np.ndarray) -> np.ndarray:
    """W(Theta)^-1 of shape (N, 3, 3), in closed form (omega = W^-1 Theta_dot):

        W^-1 = [[1, 0, -s_theta], [0, c_phi, s_phi c_theta], [0, -s_phi, c_phi c_theta]]

    (Beard & McLain, *Small Unmanned Aircraft*, 2012, eq. 3.3 inverted; exact wherever W is defined.)
    """
    phi, theta = attitude[:, 0], attitude[:, 1]
    sp, cp = np.sin(phi), np.cos(phi)
    st, ct = np.sin(theta), np.cos(theta)
    Winv = np.zeros(attitude.shape[:-1] + (3, 3))
    Winv[:, 0, 0] = 1.0
    Winv[:, 0, 2] = -st
    Winv[:, 1, 1] = cp
    Winv[:, 1, 2] = sp * ct
    Winv[:, 2, 1] = -sp
    Winv[:, 2, 2] = cp * ct
    return Winv


def mat_vec(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise M_n v_n for matrices (N, a, b) and vectors (N, b): shape (N, a)."""
    return np.matmul(M, v[..., None])[..., 0]


def gyroscopic_torque(omega: np.ndarray, J: np.ndarray) -> np.ndarray:
    """omega x (J omega) for rates (N, 3) and inertia diagonals J of shape (3,) or (N, 3)."""
    h = J * omega
    p, q, r = omega[:, 0], omega[:, 1], omega[:, 2]
    hx, hy, hz = h[:, 0], h[:, 1], h[:, 2]
    # the cross product written out (np.cross computes the same products; its axis handling costs ~20 us)
    return np.stack([q * hz - r * hy, r * hx - p * hz, p * hy - q * hx], axis=1)


def derivatives(x: np.ndarray, u: np.ndarray, w: np.ndarray, J: np.ndarray) -> np.ndarray:
    """x_dot of the attitude plant, batch-first.

    :param x: states (N, 6) = [phi, theta, psi, p, q, r]
    :param u: applied (saturated) torques (N, 3), N m
    :param w: external disturbance torques d_tau (N, 3), N m
    :param J: inertia diagonals, shape (3,) or (N, 3), kg m^2 (one per copy when they are randomised)
    """
    attitude, omega = x[:, :3], x[:, 3:]
    theta_dot = mat_vec(euler_rate_matrix(attitude), omega)
    omega_dot = (u + w - gyroscopic_torque(omega, J)) / J
    return np.concatenate([theta_dot, omega_dot], axis=1)
