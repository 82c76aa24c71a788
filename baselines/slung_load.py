"""Controllers for ``uavgym/SlungLoad-v0`` (paper 004): the CFO + finite-time energy-based anti-swing expert
and its rivals.

Paper: Yu, Li, Yan, Fang, Zhang, Cheng, "Robust finite-time anti-swing control for quadrotor slung-load
system based on compensation function observer", PLOS ONE 2026.
The paper's equations were lost; what is implemented is a reconstruction from its text and the sources it
cites (docs/MODELS.md, paper 004), with the choices marked below.

All controllers see the :class:`uavgym.control.Measurement` (the 10-entry state, the reference p_Qd with two
derivatives, the input applied over the last period) and the nominal plant
(:class:`~uavgym.plants.slung_load.SlungLoadParams`, ``spec.model``); they are batch-first.

**Control law (49)** (reconstructed, docs/MODELS.md, paper 004: the paper's exact (49) is not recoverable;
this keeps its ingredients: finite-time position and velocity feedback, disturbance compensation by the
observer, a swing term, a regularising epsilon)::

    U1 = (m_Q + m_L) (g e3 + p_Qd'') - d_hat - K_p sig^r(e1) - K_d sig^rv(e_v) + K_s rho + K_sv rho'

- (m_Q + m_L) p_Qd'': **our** feed-forward of the reference acceleration (zero for the paper's set point;
  without it a trajectory is tracked with an error of about (m_Q + m_L) |p_Qd''| / K_p);
- e1 = p_Q - p_Qd, e_v = V_Q - p_Qd' (25)-(26); sig^r(x) = x (|x| + eps)^(r - 1) elementwise, eps = 1e-4
  (ours; sig^1 is the identity);
- r = 0.9 (paper); rv = r by default, one power on the position and the velocity term (docs/MODELS.md,
  paper 004);
- gains **ours**: K_p = 2 N/m and K_d = 3 N s/m *at a reference error* e_ref = 0.05 m, i.e. the
  finite-time gain is K e_ref^(1 - r), so the finite-time and linear ("NF") laws exert the same force at
  5 cm, the finite-time one less above it and more below it (a reconstruction of the paper,
  docs/MODELS.md, paper 004, matched them at 1 m, where the finite-time law was no faster than NF;
  ``uavgym reproduce 004``, table (d), compares the tunings);
  K_s = 2 N/m, K_sv = 3 N s/m;
- rho = l (q + e3) is the payload's displacement from hanging straight down and rho' = l J_s [alpha', beta']
  (36): the +K_s rho term moves the quadrotor toward the payload, which takes energy out of the swing;
- d_hat: the observer's force-level disturbance, the first three rows of R(n) z3_hat (z3 = R^-1 d_bar, so
  these rows estimate the force d on the quadrotor).

**The paper's energy constants.** S_Q = 0.011, S_L = 26 weight the energy function (41)
E = S_Q f_Q + S_L E_L, and k5 = S_L m_L l appears in (49). How they enter (49) is lost with the
equation; in our law they set no gain (K_sv = k5 = S_L m_L l = 5.2 N s/m would be one reading; we keep
K_sv = 3 N s/m, docs/MODELS.md, paper 004). The controllers report E(t) (:attr:`EnergyAntiSwing.energy`,
with the velocity error of (42)-(45)) so the reproduction can check that it decays.

**Observers** (:mod:`baselines.observers`): the CFO (15) with the three gain groups of Fig. 10
(:data:`CFO_GROUPS`; eta1 = 0.1, eta2 = 2 from a public re-implementation of the paper, not confirmed
to be the paper's), or the linear ESO with omega_o = 20 rad/s (ours; both in docs/MODELS.md,
paper 004). Both estimate z3 = R^-1 d_bar over the 5 coordinates with the nominal model; the model rate is
R^-1 (F - C n' - G) = :func:`uavgym.plants.slung_load.derivatives` with d = 0.

- :class:`CFOAntiSwing` (``paper``): CFO + the finite-time energy anti-swing law.
- :class:`ESOAntiSwing` (``eso``): the same law with the ESO.
- :class:`NFAntiSwing` (``nf``): the same without the finite-time powers (r = 1).
- :class:`WAAntiSwing` (``wa``): without the anti-swing term (K_s = K_sv = 0).
- :class:`WDOAntiSwing` (``wdo``): without disturbance compensation (d_hat = 0, no observer).
- :class:`SwingPID` (``pid``): position PID plus swing PID (Sec. 4's PID).
"""

from __future__ import annotations

import numpy as np

from baselines.observers import CompensationFunctionObserver, ExtendedStateObserver
from uavgym.control import ControlSpec, Measurement, Restarts
from uavgym.kernels import python_of
from uavgym.plants import slung_load as plant
from uavgym.validation import require_positive

CFO_GROUPS: dict[str, dict[str, float]] = {
    "G1": {"n1": 2.0, "n2": 20.0, "eta1": 0.1, "eta2": 2.0},
    "G2": {"n1": 0.2, "n2": 2.0, "eta1": 0.1, "eta2": 2.0},
    "G3": {"n1": 0.2, "n2": 0.2, "eta1": 0.1, "eta2": 2.0},
}
"""Fig. 10's CFO gain groups: N1 = n1 I5, N2 = n2 I5 (paper); eta1, eta2 (a re-implementation's)."""

ESO_BANDWIDTH = 20.0
"""omega_o (rad/s) of the comparison ESO: Ns = (60, 1200, 8000) (ours; docs/MODELS.md, paper 004)."""

EPSILON = 1e-4
"""eps of the regularised signed power (m or m/s; ours)."""

E3 = np.array([0.0, 0.0, 1.0])


def sig(x: np.ndarray, r: float, eps: float = EPSILON) -> np.ndarray:
    """x (|x| + eps)^(r - 1): the signed power |x|^r sign(x) regularised at 0 (exactly x for r = 1)."""
    if r == 1.0:
        return x
    return x * (np.abs(x) + eps) ** (r - 1.0)


def _check_model(spec: ControlSpec, name: str) -> plant.SlungLoadParams:
    if not isinstance(spec.model, plant.SlungLoadParams):
        raise TypeError(
            f"{name} controls uavgym/SlungLoad-v0 (a SlungLoadParams model); got {type(spec.model).__name__}"
        )
    return spec.model


class EnergyAntiSwing:
    """The law (49) (module docstring) with a disturbance observer; the rivals are this class with other
    settings. Its arithmetic, observer included, is written once, in
    :func:`baselines.kernels_slung_load.energy_anti_swing_act` (compiled, or its Python source with
    ``use_kernel = False`` or kernels off); the observer objects hold the observer's gains and state.

    :param spec: the env's control spec (``model`` a :class:`SlungLoadParams`)
    :param num_envs: copies
    :param observer: ``"cfo"``, ``"eso"`` or None (no disturbance compensation)
    :param group: CFO gain group, ``"G1"`` (default), ``"G2"`` or ``"G3"`` (:data:`CFO_GROUPS`)
    :param r: finite-time power of the position term (paper: 0.9; 1 = linear)
    :param velocity_power: power of the velocity term; None = r (one power, as in our (49)). The
        homogeneous pair 2 r / (1 + r) (Bhat & Bernstein, MCSS 17, 2005) is an alternative that table (d)
        of the reproduction compares
    :param kp: position gain (N/m) at the reference error ``e_ref``
    :param kd: velocity gain (N s/m) at ``e_ref`` (read in m/s)
    :param e_ref: the error (m) at which the finite-time terms equal the linear ones
    :param ks: swing-offset gain K_s (N/m)
    :param ksv: swing-rate gain K_sv (N s/m)
    :param observer_start: ``"measured"`` (observer states start at the measurement, the default) or
        ``"zero"`` (they start at zero: the initial-state error that shows an observer's peaking)
    :param energy_weights: (S_Q, S_L) of the energy function the controller reports (paper: 0.011, 26)
    """

    def __init__(self, spec: ControlSpec, num_envs: int = 1, observer: str | None = "cfo", group: str = "G1",
                 r: float = 0.9, velocity_power: float | None = None, kp: float = 2.0, kd: float = 3.0,
                 e_ref: float = 0.05, ks: float = 2.0, ksv: float = 3.0, observer_start: str = "measured",
                 energy_weights: tuple[float, float] = (0.011, 26.0)) -> None:
        self.model = _check_model(spec, type(self).__name__)
        if observer not in ("cfo", "eso", None):
            raise ValueError(f"observer must be 'cfo', 'eso' or None, got {observer!r}")
        if group not in CFO_GROUPS:
            raise ValueError(f"unknown CFO gain group {group!r}; available: {', '.join(CFO_GROUPS)}")
        if not 0 < r <= 1:
            raise ValueError(f"r must lie in (0, 1], got {r!r}")
        if observer_start not in ("measured", "zero"):
            raise ValueError(f"observer_start must be 'measured' or 'zero', got {observer_start!r}")
        for name, v in (("kp (N/m)", kp), ("kd (N s/m)", kd), ("e_ref (m)", e_ref)):
            require_positive(name, v)
        self.spec, self.num_envs, self.dt = spec, num_envs, float(spec.dt)
        self.r = float(r)
        self.rv = self.r if velocity_power is None else float(velocity_power)
        self.kp = kp * e_ref ** (1.0 - self.r)
        self.kd = kd * e_ref ** (1.0 - self.rv)
        self.ks, self.ksv = float(ks), float(ksv)
        self.observer_start = observer_start
        self.energy_weights = energy_weights
        shape = (num_envs, 5)
        self.observer_kind = observer
        if observer == "cfo":
            g = CFO_GROUPS[group]
            self.observer = CompensationFunctionObserver(
                np.full(5, g["n1"]), np.full(5, g["n2"]), g["eta1"], g["eta2"], shape)
        elif observer == "eso":
            w = ESO_BANDWIDTH
            self.observer = ExtendedStateObserver((3 * w, 3 * w**2, w**3), shape)
        else:
            self.observer = None
        #: the force-level disturbance estimate d_hat (N, 3), N, used at the last act()
        self.disturbance_estimate = np.zeros((num_envs, 3))
        #: the energy function E = S_Q f_Q + S_L E_L with the velocity errors of (42)-(45) (N,), J
        self.energy = np.zeros(num_envs)
        self._previous = np.zeros((num_envs, 10))
        self._restarts = Restarts(num_envs)
        self.use_kernel = True
        """Run :func:`baselines.kernels_slung_load.energy_anti_swing_act` compiled (True) or as its Python source
        (False): the same arithmetic."""
        self._kernel_args = self._build_kernel_args()

    def _build_kernel_args(self) -> tuple:
        """(params, kind, zero_start, gains, the observer's six state arrays) for the kernel."""
        from baselines import kernels_slung_load as k

        p, obs, n = self.model, self.observer, self.num_envs
        params = np.empty(k.NUM_PARAMS)
        params[[k.QUAD_MASS, k.LOAD_MASS, k.CABLE, k.GRAVITY]] = p.quad_mass, p.load_mass, p.cable_length, p.gravity
        params[[k.R, k.RV, k.KP, k.KD, k.KS, k.KSV]] = self.r, self.rv, self.kp, self.kd, self.ks, self.ksv
        params[[k.SQ, k.SL, k.EPSILON, k.DT]] = *self.energy_weights, EPSILON, self.dt
        gains = np.zeros((3, 5))
        if self.observer_kind == "cfo":
            params[[k.ETA1, k.ETA2]] = obs.eta1, obs.eta2
            gains[0], gains[1] = obs.n1, obs.n2
            state = (obs.z1_hat, obs.z2_hat, obs.z0, obs.estimate, obs._e1, obs._e2)
        elif self.observer_kind == "eso":
            params[[k.ETA1, k.ETA2]] = np.nan
            gains[:] = np.stack([np.broadcast_to(g, (5,)) for g in (obs.ns1, obs.ns2, obs.ns3)])
            state = (obs.z1_hat, obs.z2_hat, np.zeros((n, 5)), obs.estimate, obs._e1, np.zeros((n, 5)))
        else:
            params[[k.ETA1, k.ETA2]] = np.nan
            state = tuple(np.zeros((n, 5)) for _ in range(6))
        return (params, k.OBSERVERS[self.observer_kind], self.observer_start == "zero", gains) + state

    def reset(self, seed: int | None = None, mask: np.ndarray | None = None) -> None:
        """Restart all copies (or those where ``mask`` is True) at their next measurement."""
        self._restarts.request(mask)

    def act(self, m: Measurement) -> np.ndarray:
        """U1 (N, 3) for the measurement (before saturation) (:func:`baselines.kernels_slung_load.energy_anti_swing_act`)."""
        from baselines.kernels_slung_load import energy_anti_swing_act

        n = self.num_envs
        m.check_shapes(f"{type(self).__name__} (slung-load plant)", n, 10, 3, 3)
        kernel = energy_anti_swing_act if self.use_kernel else python_of(energy_anti_swing_act)
        u = np.empty((n, 3))
        kernel(np.ascontiguousarray(m.y, dtype=float), np.ascontiguousarray(m.reference, dtype=float),
               np.ascontiguousarray(m.last_input, dtype=float), np.asarray(m.first, dtype=bool),
               self._restarts.pending, *self._kernel_args, self._previous, self.disturbance_estimate, self.energy, u)
        return u


class CFOAntiSwing(EnergyAntiSwing):
    """Paper 004's expert: CFO (15), gain group G1, + the finite-time energy anti-swing law (49), r = 0.9.
    Arguments: :class:`EnergyAntiSwing`."""


class ESOAntiSwing(EnergyAntiSwing):
    """The ESO-based version: the same law with the linear ESO (omega_o = 20 rad/s, position innovation
    only). Arguments: :class:`EnergyAntiSwing`."""

    def __init__(self, spec: ControlSpec, num_envs: int = 1, **kwargs) -> None:
        kwargs.setdefault("observer", "eso")
        super().__init__(spec, num_envs, **kwargs)


class NFAntiSwing(EnergyAntiSwing):
    """"NF": the energy-function law without the finite-time powers (r = 1, linear K_p, K_d). Arguments:
    :class:`EnergyAntiSwing`."""

    def __init__(self, spec: ControlSpec, num_envs: int = 1, **kwargs) -> None:
        kwargs.setdefault("r", 1.0)
        super().__init__(spec, num_envs, **kwargs)


class WAAntiSwing(EnergyAntiSwing):
    """"WA": the paper's controller without the anti-swing term (K_s = K_sv = 0). Arguments:
    :class:`EnergyAntiSwing`."""

    def __init__(self, spec: ControlSpec, num_envs: int = 1, **kwargs) -> None:
        kwargs.setdefault("ks", 0.0)
        kwargs.setdefault("ksv", 0.0)
        super().__init__(spec, num_envs, **kwargs)


class WDOAntiSwing(EnergyAntiSwing):
    """"WDO": the paper's controller without disturbance compensation (no observer, d_hat = 0). Arguments:
    :class:`EnergyAntiSwing`."""

    def __init__(self, spec: ControlSpec, num_envs: int = 1, **kwargs) -> None:
        kwargs.setdefault("observer", None)
        super().__init__(spec, num_envs, **kwargs)


class SwingPID:
    """The paper's PID comparison (Sec. 4; the formula was blank, so this form is ours): a PID on the
    position error plus a PID on the swing angles, mapped to the horizontal axes with the sign that moves
    the quadrotor toward the payload (alpha on x, beta on y)::

        U1 = (m_Q + m_L) (g e3 + p_Qd'') - sp1 e1 - si1 int e1 - sd1 e1' + P (sp2 theta + si2 int theta + sd2 theta')

    with theta = [alpha, beta], P = [[1, 0], [0, 1], [0, 0]] and e1' = V_Q - p_Qd' (the reference
    feed-forward as in :class:`EnergyAntiSwing`, ours; zero for a set point). Gains (ours;
    docs/MODELS.md, paper 004): sp1 = 2, si1 = 0.2, sd1 = 3, sp2 = 2, si2 = 0, sd2 = 1. The integrals are
    forward Euler sums at the control period.

    :param spec: the env's control spec
    :param num_envs: copies
    :param gains: (sp1, si1, sd1, sp2, si2, sd2)
    """

    def __init__(self, spec: ControlSpec, num_envs: int = 1,
                 gains: tuple[float, float, float, float, float, float] = (2.0, 0.2, 3.0, 2.0, 0.0, 1.0)) -> None:
        self.model = _check_model(spec, type(self).__name__)
        self.spec, self.num_envs, self.dt = spec, num_envs, float(spec.dt)
        self.gains = tuple(float(g) for g in gains)
        self.position_integral = np.zeros((num_envs, 3))
        self.swing_integral = np.zeros((num_envs, 2))
        self._restarts = Restarts(num_envs)

    def reset(self, seed: int | None = None, mask: np.ndarray | None = None) -> None:
        """Restart all copies (or those where ``mask`` is True) at their next measurement."""
        self._restarts.request(mask)

    def act(self, m: Measurement) -> np.ndarray:
        """U1 (N, 3) for the measurement (before saturation)."""
        start = self._restarts.take(m.first)
        self.position_integral[start] = 0.0
        self.swing_integral[start] = 0.0
        sp1, si1, sd1, sp2, si2, sd2 = self.gains
        y, ref = m.y, m.reference
        e1, ed = y[:, :3] - ref[:, 0], y[:, 5:8] - ref[:, 1]
        theta, theta_dot = y[:, 3:5], y[:, 8:10]
        u = (self.model.weight * E3 + self.model.total_mass * ref[:, 2]
             - sp1 * e1 - si1 * self.position_integral - sd1 * ed)
        u[:, :2] += sp2 * theta + si2 * self.swing_integral + sd2 * theta_dot
        self.position_integral += self.dt * e1
        self.swing_integral += self.dt * theta
        return u
