"""Controllers for ``uavgym/FixedWingAttitude-v0`` (paper 001): the observer-based anti-saturation
backstepping expert and two rivals.

Paper: Yuan, Wu, Shao, Chen, "Anti-saturation control of fixed-wing UAVs under disturbances and sensor
faults", Acta Aeronautica et Astronautica Sinica, 2025 (what we use
of it and its status: docs/MODELS.md, paper 001). Every controller sees only the
:class:`uavgym.control.Measurement` (y = [sat1(chi1 + s), p, q, r], the reference chi1d with two derivatives,
the moment applied over the last period) and the env's nominal
:class:`~uavgym.plants.fixed_wing_attitude_model.FixedWingModel` (f1, g1, f2, g2 at the trim point). Batch-first:
arrays are (N, 3), one column per channel (alpha, beta, mu / p, q, r).

- :class:`ObserverBackstepping`: the expert (state observer with RBFNNs, fault observer, two disturbance
  observers, auxiliary anti-saturation system, first-order command filter, backstepping laws).
- :class:`TraditionalBackstepping`: the paper's comparison: the same ke1, ke2 and command filter, no
  observers, no auxiliary system, working on the raw measurement.
- :class:`CascadedPID`: attitude PI -> body-rate command -> rate PI -> moment (conditional-integration
  anti-windup), the loop fixed-wing autopilots fly.
"""

from __future__ import annotations

import numpy as np

from baselines.command_filter import FirstOrderCommandFilter
from uavgym.control import ControlSpec, Measurement, Restarts
from uavgym.effects.saturation import saturate
from uavgym.kernels import python_of
from uavgym.plants.fixed_wing_attitude_model import FixedWingModel, g1


def _mv(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Batched matrix-vector product A (N, 3, 3) or (3, 3) times v (N, 3)."""
    return np.einsum("nij,nj->ni", A, v) if A.ndim == 3 else np.einsum("ij,nj->ni", A, v)


class _Base:
    """The model, limits and episode-start bookkeeping every controller here shares."""

    def __init__(self, spec: ControlSpec, num_envs: int) -> None:
        if not isinstance(spec.model, FixedWingModel):
            raise TypeError(f"{type(self).__name__} controls uavgym/FixedWingAttitude-v0 (a FixedWingModel); "
                            f"got {type(spec.model).__name__}")
        self.spec, self.num_envs, self.dt = spec, num_envs, float(spec.dt)
        self.model: FixedWingModel = spec.model
        self.limit = np.asarray(spec.input_high, dtype=float)
        self.g2 = self.model.g2()
        self.g2_inv = np.linalg.inv(self.g2)
        self._restarts = Restarts(num_envs)

    def reset(self, seed: int | None = None, mask: np.ndarray | None = None) -> None:
        """Restart all copies (or those where ``mask`` is True) at their next measurement."""
        self._restarts.request(mask)


def rbf_centres() -> np.ndarray:
    """The centres (25, 2) of the expert's per-channel Gaussian RBF networks on (chi1_hat_i, chi2_hat_i) (our
    choice, docs/MODELS.md): a 5 x 5 grid over [-0.5, 0.5] rad x [-1, 1] rad/s."""
    a, r = np.meshgrid(np.linspace(-0.5, 0.5, 5), np.linspace(-1.0, 1.0, 5), indexing="ij")
    return np.stack([a.ravel(), r.ravel()], axis=1)


class ObserverBackstepping(_Base):
    """Paper 001's expert, its typos corrected and our choices where it is silent (docs/MODELS.md, paper 001).

    Observers (per channel, vector form):

    - output saturation (**our choice**): a reading clipped at +-u_bar_1 only says that chi1 + s lies at or
      beyond the limit, so the attitude innovation is one-sided there: with r = y1 - s_hat - chi1_hat,
      e_o1 = r inside the limits and e_o1 = max(sign(y1) r, 0) sign(y1) on a clipped channel (the estimate
      is pulled out to the limit, never back in); the fault-corrected attitude is x1 = chi1_hat + e_o1, and
      e_o2 = y2 - chi2_hat (the printed C(chi_hat - chi_hat) read as the measured minus the estimated output);
    - state observer with the RBFNN psi_hat^T phi for what the nominal model misses (rho = 0.001):

          chi1_hat_dot = rho chi1_hat + f1(chi1_hat) + psi1^T phi + d1_hat + g1(chi1_hat) chi2_hat + C1 e_o1
          chi2_hat_dot = rho chi2_hat + f2(chi1_hat, chi2_hat) + psi2^T phi + d2_hat + g2 sat(tau) + C2 e_o2

      with per channel phi_k = exp(-||(chi1_hat_i, chi2_hat_i) - c_k||^2 / b^2) over :func:`rbf_centres`,
      b = 1, and the sigma-modified adaptation psi_hat_dot = Gamma (phi e_o - sigma psi_hat) (e_o1 for psi1,
      e_o2 for psi2; Gamma = the paper's K1 = 5, our mapping; sigma = 0.01, ours);
    - fault observer (the paper's kappa = A1 = 10, our mapping):
      s_hat_dot = kappa gate (y1 - s_hat - chi1_hat) - s_hat / epsilon_s, gate = 1 inside the output limits
      and 0 on a clipped channel, with a slow leakage (our choice, epsilon_s = 10 s: the printed
      tanh(nu / eps) term has no recoverable meaning). The fault is not observable from y1 (see
      ``uavgym reproduce 001``): this observer cannot converge, and a large kappa mistakes fast attitude
      innovations (gusts) for faults;
    - disturbance observers (the nonlinear DO of Chen, IEEE TIE 47(4), 2000; iota1 = iota2 = B1 = 2, our
      mapping): d_hat = eta + iota x, eta_dot = -iota eta - iota (iota x + model(x)), so
      d_hat_dot = iota (x_dot - model - d_hat): on x1 with model rho x1 + f1(x1) + psi1^T phi + g1(x1) y2,
      and on y2 with model rho y2 + f2(x1, y2) + psi2^T phi + g2 sat(tau).

    Controller (derived so that the Lyapunov function of e1, e2 decreases; the signs of the xi terms
    follow from our definition of the auxiliary system):

          xi1_dot = -tau1 xi1 + g1 xi2,   xi2_dot = -tau2 xi2 + g2 (sat(tau) - tau)
          e1 = chi1_hat - chi1d - xi1,   e2 = chi2_hat - alpha - xi2
          alpha_d = g1^-1 [-F1 - ke1 e1 + chi1d_dot - tau1 xi1 - C1 e_o1],  F1 = rho chi1_hat + f1 + psi1^T phi + d1_hat
          eps_alpha alpha_dot + alpha = alpha_d                      (first-order command filter)
          tau = g2^-1 [-F2 - ke2 e2 - g1^T e1 + alpha_dot - tau2 xi2 - C2 e_o2 - delta_hat tanh(e2 / eps)],
          delta_hat_dot = gamma_d (e2 tanh(e2 / eps) - sigma_d delta_hat)

    with F2 = rho chi2_hat + f2 + psi2^T phi + d2_hat. The paper's numbers: rho = 0.001, C1 = 0.2, C2 = 0.5,
    tau1 = 0.5, tau2 = 0.3, ke1 = 10, ke2 = 2, A1 = 10, B1 = 2, K1 = 5; ours: eps_alpha = 0.02 s, eps = 0.1,
    gamma_d = 1, sigma_d = 0.1, RBF sigma = 0.01. Everything is discretised by forward Euler at the control
    period (the command filter exactly, :class:`~baselines.command_filter.FirstOrderCommandFilter`), the
    observers propagated with the input actually applied (``Measurement.last_input``). The arithmetic is
    written once, in :func:`baselines.kernels_fixed_wing_attitude.observer_backstepping_act` (compiled, or its Python
    source with ``use_kernel = False`` or kernels off).

    :param spec: the env's control spec (``model`` a :class:`FixedWingModel`)
    :param num_envs: copies
    :param fault_gain: kappa of the fault observer (1/s); default the paper's A1 = 10 (our mapping)
    :param auxiliary: run the auxiliary anti-saturation system (False keeps xi1 = xi2 = 0: the ablation
        ``uavgym reproduce 001`` compares with)
    """

    RHO, C1, C2 = 0.001, 0.2, 0.5
    KAPPA, IOTA, GAMMA = 10.0, 2.0, 5.0
    TAU1, TAU2, KE1, KE2 = 0.5, 0.3, 10.0, 2.0
    EPS_ALPHA, EPS, FAULT_LEAK = 0.02, 0.1, 10.0
    DELTA_GAIN, DELTA_LEAK, RBF_LEAK, RBF_WIDTH = 1.0, 0.1, 0.01, 1.0

    def __init__(self, spec: ControlSpec, num_envs: int = 1, fault_gain: float = KAPPA, auxiliary: bool = True) -> None:
        from baselines import kernels_fixed_wing_attitude as k
        from uavgym.plants.fixed_wing_attitude import aero_constants
        from uavgym.plants.fixed_wing_attitude_model import inertia_constants

        super().__init__(spec, num_envs)
        self.auxiliary = bool(auxiliary)
        if not (np.isfinite(fault_gain) and fault_gain >= 0):
            raise ValueError(f"fault_gain must be >= 0 (1/s), got {fault_gain!r}")
        self.kappa = float(fault_gain)
        lim = self.model.output_limit
        self.out_limit = np.full(3, np.nan) if lim is None else np.asarray(lim, dtype=float)
        self.centres = rbf_centres()
        self.state = np.zeros((num_envs, k.NUM_STATE, 3))
        """Per copy, the rows :data:`baselines.kernels_fixed_wing_attitude.CHI1` ... ``GATE``: observers, auxiliary
        system, robust gain, last command, RBF outputs, command filter and the last measurement."""
        self._chi1, self._fault, self._d1, self._d2, self._nn1, self._nn2 = (
            self.state[:, row] for row in (k.CHI1, k.FAULT, k.D1, k.D2, k.NN1, k.NN2))
        self.weights = np.zeros((num_envs, 2, 3, len(self.centres)))
        """psi1_hat, psi2_hat (N, 2, 3, 25): per copy, network, channel and centre."""
        self.use_kernel = True
        """Run the kernel compiled (True) or as its Python source (False): the same arithmetic."""
        md = self.model
        params = np.empty(k.NUM_PARAMS)
        names = ("RHO", "C1", "C2", "IOTA", "GAMMA", "TAU1", "TAU2", "KE1", "KE2", "EPS_ALPHA", "EPS", "FAULT_LEAK",
                 "DELTA_GAIN", "DELTA_LEAK", "RBF_LEAK", "RBF_WIDTH")
        params[[getattr(k, n) for n in names]] = [getattr(self, n) for n in names]
        params[[k.KAPPA, k.AIRSPEED, k.DENSITY, k.THRUST, k.DT]] = self.kappa, md.airspeed, md.density, md.thrust, self.dt
        params[k.DECAY] = np.exp(-self.dt / self.EPS_ALPHA)
        self._kernel_args = (params, aero_constants(md.params), inertia_constants(md.params),
                             np.ascontiguousarray(self.g2), np.ascontiguousarray(self.g2_inv), self.out_limit,
                             lim is not None, self.centres, self.auxiliary)

    @property
    def attitude_estimate(self) -> np.ndarray:
        """chi1_hat (N, 3) (rad) at the last measurement."""
        return self._chi1.copy()

    @property
    def fault_estimate(self) -> np.ndarray:
        """s_hat (N, 3) (rad) at the last measurement."""
        return self._fault.copy()

    @property
    def disturbance_estimate(self) -> np.ndarray:
        """The lumped d2 estimate d2_hat + psi2^T phi (N, 3) (rad/s^2) at the last measurement: what the
        observer adds to the nominal f2 + g2 tau (the RBFNN and the disturbance observer share the job)."""
        return self._d2 + self._nn2

    @property
    def d1_estimate(self) -> np.ndarray:
        """The lumped d1 estimate d1_hat + psi1^T phi (N, 3) (rad/s) at the last measurement."""
        return self._d1 + self._nn1

    def act(self, m: Measurement) -> np.ndarray:
        """The moment command (N, 3), N m, for the measurement ``m``
        (:func:`baselines.kernels_fixed_wing_attitude.observer_backstepping_act`)."""
        from baselines.kernels_fixed_wing_attitude import observer_backstepping_act

        n = self.num_envs
        m.check_shapes(f"{type(self).__name__} (fixed-wing plant)", n, 6, 3, 3)
        kernel = observer_backstepping_act if self.use_kernel else python_of(observer_backstepping_act)
        tau = np.empty((n, 3))
        kernel(np.ascontiguousarray(m.y, dtype=float), np.ascontiguousarray(m.reference, dtype=float),
               np.ascontiguousarray(m.last_input, dtype=float), np.asarray(m.first, dtype=bool),
               self._restarts.pending, *self._kernel_args, self.state, self.weights,
               np.empty((3, len(self.centres))), tau)
        return tau


class SlowFaultObserverBackstepping(ObserverBackstepping):
    """:class:`ObserverBackstepping` with a slow fault observer, kappa = 1 1/s (**our variant**; the paper's
    A1 = 10 stays the expert's default). ``uavgym reproduce 001`` shows why it exists: the fault is not
    observable from the attitude reading, and a fast fault observer takes the gust for a fault, while
    kappa = 1 tracks all three angles to about the fault's size and recovers from the gust at once."""

    def __init__(self, spec: ControlSpec, num_envs: int = 1, auxiliary: bool = True) -> None:
        super().__init__(spec, num_envs, fault_gain=1.0, auxiliary=auxiliary)


class TraditionalBackstepping(_Base):
    """Paper 001's comparison, "traditional backstepping": the same ke1 = 10, ke2 = 2 and first-order command
    filter (eps_alpha = 0.02 s, ours), the nominal model, and none of the observers or the auxiliary system;
    the measured attitude y1 (faulty, saturated) stands for chi1 and the gyros for chi2:

        e1 = y1 - chi1d,  alpha_d = g1(y1)^-1 [-f1(y1) - ke1 e1 + chi1d_dot],  eps_alpha alpha_dot + alpha = alpha_d
        e2 = y2 - alpha,  tau = g2^-1 [-f2(y1, y2) - ke2 e2 - g1^T e1 + alpha_dot]

    :param spec: the env's control spec
    :param num_envs: copies
    """

    KE1, KE2, EPS_ALPHA = ObserverBackstepping.KE1, ObserverBackstepping.KE2, ObserverBackstepping.EPS_ALPHA

    def __init__(self, spec: ControlSpec, num_envs: int = 1) -> None:
        super().__init__(spec, num_envs)
        self.filter = FirstOrderCommandFilter(self.EPS_ALPHA, (num_envs, 3))

    def act(self, m: Measurement) -> np.ndarray:
        start = self._restarts.take(m.first)
        y1, y2, ref = m.y[:, :3], m.y[:, 3:6], m.reference
        G1 = g1(y1)
        e1 = y1 - ref[:, 0]
        alpha_d = np.linalg.solve(G1, (-self.model.f1(y1) - self.KE1 * e1 + ref[:, 1])[..., None])[..., 0]
        if start.any():
            self.filter.start(start, alpha_d)
        alpha, alpha_dot = self.filter.step(self.dt, alpha_d)
        e2 = y2 - alpha
        v = -self.model.f2(y1, y2) - self.KE2 * e2 - np.einsum("nji,nj->ni", G1, e1) + alpha_dot
        return _mv(self.g2_inv, v)


class CascadedPID(_Base):
    """Cascaded PI attitude control (our design, the structure of common fixed-wing autopilots, e.g. Beard &
    McLain ch. 6, written for the wind-axis angles):

        omega_c = g1(y1)^-1 [chi1d_dot + K_p e + K_i int e],  e = chi1d - y1          (outer loop, kinematics only)
        tau = J [K_w (omega_c - y2) + K_wi int (omega_c - y2)] + M_trim                   (inner loop)

    K_p = 2 1/s, K_i = 0.5 1/s^2, K_w = 10 1/s, K_wi = 25 1/s^2 (ours); g1^-1 maps attitude rates to body
    rates and is the only model it uses, plus J and the trim moment of the nominal model. Anti-windup by
    conditional integration: the integrators of an axis stop while its moment is saturated and the error
    would push it further.

    :param spec: the env's control spec
    :param num_envs: copies
    """

    KP, KI, KW, KWI = 2.0, 0.5, 10.0, 25.0

    def __init__(self, spec: ControlSpec, num_envs: int = 1) -> None:
        super().__init__(spec, num_envs)
        from uavgym.plants.fixed_wing_attitude import trim

        self.J = self.model.params.J
        self.trim_moment = trim(self.model.params).moment
        self.int_att = np.zeros((num_envs, 3))
        self.int_rate = np.zeros((num_envs, 3))

    def act(self, m: Measurement) -> np.ndarray:
        start = self._restarts.take(m.first)
        self.int_att[start] = 0.0
        self.int_rate[start] = 0.0
        y1, y2, ref = m.y[:, :3], m.y[:, 3:6], m.reference
        e = ref[:, 0] - y1
        omega_c = np.linalg.solve(g1(y1), (ref[:, 1] + self.KP * e + self.KI * self.int_att)[..., None])[..., 0]
        er = omega_c - y2
        tau = _mv(self.J, self.KW * er + self.KWI * self.int_rate) + self.trim_moment
        pushing = (np.abs(tau) >= self.limit) & (np.sign(_mv(self.J, er)) == np.sign(tau))
        self.int_rate = self.int_rate + np.where(pushing, 0.0, self.dt * er)
        self.int_att = self.int_att + np.where(pushing.any(axis=1, keepdims=True), 0.0, self.dt * e)
        return saturate(tau, self.limit)
