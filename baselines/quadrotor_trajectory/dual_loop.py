"""The dual-loop structure shared by the five controllers of ``uavgym/QuadrotorTrajectory-v0`` (paper 003),
written once in :class:`DualLoopController`:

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
   :func:`uavgym.plants.quadrotor_trajectory.inputs_to_thrusts`), with U1 first moved into the range where the
   torques U2..U4 still fit inside the rotor limits (our choice; without it a large thrust demand saturates
   all four rotors and removes every torque).

A controller is this structure with one :class:`ChannelLaw` subclass in both loops (its own gains in each)
and, for NPBSSM, a disturbance observer (:meth:`DualLoopController.make_observer`).

``act`` is written once, for all five, in :func:`baselines.kernels_quadrotor_trajectory.dual_loop_act` (compiled, or
its Python source with ``use_kernel = False`` or kernels off), with the channel law picked by the law class's
``kernel_law``. The objects here (channel laws, filter, observer) hold the gains and the state the kernel
updates in place; their numpy methods are the same equations batch-first, the oracle that
``tests/test_expert_kernels.py`` checks the kernel against.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from uavgym.control import ControlSpec, Measurement, Restarts
from uavgym.effects.saturation import saturate
from uavgym.kernels import python_of
from uavgym.plants.quadrotor_trajectory import QuadrotorParams, inputs_to_thrusts, thrust_direction

if TYPE_CHECKING:
    from baselines.quadrotor_trajectory.npbssm import PredefinedTimeDisturbanceObserver

MAX_TILT_COMMAND = 0.6
"""|phi_d|, |theta_d| are saturated at this (rad, ~34 deg): our choice, half the env's 1.2 rad bound."""

MIN_VERTICAL_FRACTION = 0.2
"""u_z is kept >= this fraction of m g, so theta_d, phi_d stay defined (our choice)."""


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
        self.c_dot += dt * c_ddot
        self.c += dt * self.c_dot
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
    (which integrates it over one period in place, holding the channels in ``hold``); :meth:`start`
    re-initialises the copies in a boolean mask. They keep their gains dataclass in ``g``. For the kernel
    they name their law (``kernel_law``, a key of :data:`baselines.kernels_quadrotor_trajectory.LAWS`), the
    attribute holding their one state (N, 3) (``state_name``; None for a law without state) and any
    constants of the law that follow their gains in the kernel's gain vector (``kernel_constants``).
    """

    kernel_law: str = ""
    state_name: str | None = None
    kernel_constants: tuple[float, ...] = ()

    def __init__(self, shape: tuple[int, int]) -> None:
        self.shape = shape

    def kernel_gains(self) -> np.ndarray:
        """The gain vector of :func:`baselines.kernels_quadrotor_trajectory.dual_loop_act`: the gains in the order of
        its ``GAIN_FIELDS``, then ``kernel_constants``."""
        from baselines import kernels_quadrotor_trajectory as k

        fields = k.GAIN_FIELDS[k.LAWS[self.kernel_law]]
        return np.array([float(getattr(self.g, f)) for f in fields] + [float(c) for c in self.kernel_constants])

    def kernel_state(self) -> np.ndarray:
        """The law's state (N, 3) that the kernel updates in place (a spare array for a law without one)."""
        return np.zeros(self.shape) if self.state_name is None else getattr(self, self.state_name)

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
    """The dual-loop structure shared by the five controllers (the module docstring's steps 1-5).

    Subclasses set :attr:`law_class` and :meth:`default_gains` (position-loop and attitude-loop gains), and
    override :meth:`make_observer` to use a disturbance observer.

    :param spec: the env's control spec (sample time, thrust limits, nominal model)
    :param num_envs: number of copies controlled at once
    :param position: gains of the position loop (the subclass's default if None)
    :param attitude: gains of the attitude loop (the subclass's default if None)
    """

    law_class: type[ChannelLaw] = ChannelLaw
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
        self.observer = self.make_observer()
        self._restarts = Restarts(self.num_envs)
        self.last_attitude_command = np.zeros((self.num_envs, 3))
        """The filtered attitude command [phi_c, theta_c, psi_d] (N, 3) of the last ``act``, rad."""
        self.envelope = acceleration_envelope(self.model)
        self.use_kernel = True
        """Run :func:`baselines.kernels_quadrotor_trajectory.dual_loop_act` compiled (True) or as its Python source
        (False): the same arithmetic."""
        self._kernel_args = self._build_kernel_args()

    def _build_kernel_args(self) -> tuple:
        """The kernel's arguments from ``params`` to ``previous`` (:func:`baselines.kernels_quadrotor_trajectory.dual_loop_act`):
        arrays that alias the state of the laws, the filter and the observer, so the kernel updates them."""
        from baselines import kernels_quadrotor_trajectory as k

        p, n = self.model, self.num_envs
        params = np.empty(k.NUM_PARAMS)
        params[[k.MASS, k.GRAVITY, k.ARM, k.DRAG, k.THRUST_MIN, k.THRUST_MAX]] = (
            p.mass, p.gravity, p.arm_length, p.drag_coefficient, p.thrust_min, p.thrust_max)
        params[[k.IX, k.IY, k.IZ]] = p.J
        params[[k.DT, k.FILTER_OMEGA, k.MAX_TILT, k.MIN_VERTICAL]] = (
            self.spec.dt, self.filter_omega, MAX_TILT_COMMAND, MIN_VERTICAL_FRACTION)
        obs = self.observer
        if obs is None:
            observer = (np.zeros(len(k.OBSERVER_FIELDS)), np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 12)))
        else:
            gains = np.array([float(getattr(obs.gains, f)) for f in k.OBSERVER_FIELDS])
            observer = (gains, obs.xi, obs.estimate, obs._previous)
        lo, hi = (np.array(v, dtype=float) for v in self.envelope)
        return (params, lo, hi, self.position_law.kernel_gains(), self.attitude_law.kernel_gains(),
                self.position_law.kernel_state(), self.attitude_law.kernel_state(), self.command_filter.c,
                self.command_filter.c_dot) + observer

    @classmethod
    def default_gains(cls) -> tuple[LoopGains, LoopGains]:
        raise NotImplementedError

    def make_observer(self) -> PredefinedTimeDisturbanceObserver | None:
        """The disturbance observer of the N copies, or None (the rivals): its ``update(dt, y, last_input,
        start, model)`` gives D_hat (N, 6) at each measurement."""
        return None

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
        """Rotor thrusts F1..F4 (N, 4) for the measurement (the module docstring's steps 1-5, in
        :func:`baselines.kernels_quadrotor_trajectory.dual_loop_act`)."""
        from baselines import kernels_quadrotor_trajectory as k

        n = self.num_envs
        m.check_shapes(f"{type(self).__name__} (6-DOF quadrotor)", n, 12, 4, 4)
        kernel = k.dual_loop_act if self.use_kernel else python_of(k.dual_loop_act)
        out = np.empty((n, 4))
        kernel(k.LAWS[self.law_class.kernel_law], self.observer is not None, np.ascontiguousarray(m.y, dtype=float),
               np.ascontiguousarray(m.reference, dtype=float), np.ascontiguousarray(m.t, dtype=float),
               np.ascontiguousarray(m.last_input, dtype=float), np.asarray(m.first, dtype=bool), self._restarts.pending,
               *self._kernel_args, self.last_attitude_command, out)
        return out
