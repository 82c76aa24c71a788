"""Controllers for ``uavgym/FixedWingAttitude-v0`` (paper 001): the observer-based anti-saturation
backstepping expert and two rivals.

Paper: Yuan, Wu, Shao, Chen, "Anti-saturation control of fixed-wing UAVs under disturbances and sensor
faults", Acta Aeronautica et Astronautica Sinica, 2025 (what we use
of it and its status: docs/MODELS.md, paper 001). Every controller sees only the
:class:`uavgym.control.Measurement` (y = [sat1(chi1 + s), p, q, r], the reference chi1d with two derivatives,
the moment applied over the last period) and the env's nominal
:class:`~uavgym.plants.fixed_wing_model.FixedWingModel` (f1, g1, f2, g2 at the trim point). Batch-first:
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
from uavgym.plants.fixed_wing_model import FixedWingModel, g1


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


class RBFNetwork:
    """Per-channel Gaussian RBF network on (chi1_hat_i, chi2_hat_i) (our choice, docs/MODELS.md): a 5 x 5
    grid of centres over [-0.5, 0.5] rad x [-1, 1] rad/s, phi_k = exp(-||z - c_k||^2 / b^2), b = 1, and the
    sigma-modified adaptation psi_hat_dot = Gamma (phi e - sigma psi_hat) (Gamma = the paper's K1 = 5, our
    mapping; sigma = 0.01, ours), forward Euler at the control period.

    :param gain: Gamma
    :param leakage: sigma
    :param shape: (N, 3) copies x channels
    """

    def __init__(self, gain: float, leakage: float, shape: tuple[int, int]) -> None:
        a, r = np.meshgrid(np.linspace(-0.5, 0.5, 5), np.linspace(-1.0, 1.0, 5), indexing="ij")
        self.centres = np.stack([a.ravel(), r.ravel()], axis=1)  # (25, 2)
        self.width = 1.0
        self.gain, self.leakage = gain, leakage
        self.weights = np.zeros(shape + (25,))

    def basis(self, z1: np.ndarray, z2: np.ndarray) -> np.ndarray:
        """phi (N, 3, 25) at (z1, z2) (N, 3) each."""
        d = (z1[..., None] - self.centres[:, 0]) ** 2 + (z2[..., None] - self.centres[:, 1]) ** 2
        return np.exp(-d / self.width**2)

    def output(self, phi: np.ndarray) -> np.ndarray:
        """psi_hat^T phi (N, 3)."""
        return np.sum(self.weights * phi, axis=-1)

    def adapt(self, dt: float, phi: np.ndarray, error: np.ndarray) -> None:
        self.weights = self.weights + dt * self.gain * (phi * error[..., None] - self.leakage * self.weights)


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
    period, the observers propagated with the input actually applied (``Measurement.last_input``).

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
    DELTA_GAIN, DELTA_LEAK, RBF_LEAK = 1.0, 0.1, 0.01

    def __init__(self, spec: ControlSpec, num_envs: int = 1, fault_gain: float = KAPPA, auxiliary: bool = True) -> None:
        super().__init__(spec, num_envs)
        self.auxiliary = bool(auxiliary)
        if not (np.isfinite(fault_gain) and fault_gain >= 0):
            raise ValueError(f"fault_gain must be >= 0 (1/s), got {fault_gain!r}")
        self.kappa = float(fault_gain)
        shape = (num_envs, 3)
        lim = self.model.output_limit
        self.out_limit = None if lim is None else np.asarray(lim, dtype=float)
        self.chi1 = np.zeros(shape)
        self.chi2 = np.zeros(shape)
        self.s = np.zeros(shape)
        self.eta1 = np.zeros(shape)
        self.eta2 = np.zeros(shape)
        self.d1 = np.zeros(shape)
        self.d2 = np.zeros(shape)
        self.xi1 = np.zeros(shape)
        self.xi2 = np.zeros(shape)
        self.delta = np.zeros(shape)
        self.tau = np.zeros(shape)
        self.nn1_out = np.zeros(shape)
        self.nn2_out = np.zeros(shape)
        self.nn1 = RBFNetwork(self.GAMMA, self.RBF_LEAK, shape)
        self.nn2 = RBFNetwork(self.GAMMA, self.RBF_LEAK, shape)
        self.filter = FirstOrderCommandFilter(self.EPS_ALPHA, shape)
        self._y1 = np.zeros(shape)
        self._y2 = np.zeros(shape)
        self._gate = np.ones(shape)

    @property
    def attitude_estimate(self) -> np.ndarray:
        """chi1_hat (N, 3) (rad) at the last measurement."""
        return self.chi1

    @property
    def fault_estimate(self) -> np.ndarray:
        """s_hat (N, 3) (rad) at the last measurement."""
        return self.s

    @property
    def disturbance_estimate(self) -> np.ndarray:
        """The lumped d2 estimate d2_hat + psi2^T phi (N, 3) (rad/s^2) at the last measurement: what the
        observer adds to the nominal f2 + g2 tau (the RBFNN and the disturbance observer share the job)."""
        return self.d2 + self.nn2_out

    @property
    def d1_estimate(self) -> np.ndarray:
        """The lumped d1 estimate d1_hat + psi1^T phi (N, 3) (rad/s) at the last measurement."""
        return self.d1 + self.nn1_out

    def _gate_of(self, y1: np.ndarray) -> np.ndarray:
        if self.out_limit is None:
            return np.ones_like(y1)
        return (np.abs(y1) < self.out_limit * (1.0 - 1e-9)).astype(float)

    def _innovation(self, y1: np.ndarray, gate: np.ndarray) -> np.ndarray:
        """e_o1: the attitude innovation, one-sided on clipped channels (class docstring)."""
        r = y1 - self.s - self.chi1
        side = np.sign(y1)
        return gate * r + (1.0 - gate) * np.maximum(side * r, 0.0) * side

    def _propagate(self, u: np.ndarray, rows: np.ndarray) -> None:
        """Advance every observer and the auxiliary system over the last period (copies ``rows``, bool)."""
        dt, mdl = self.dt, self.model
        y1, y2, gate = self._y1, self._y2, self._gate
        c1, c2 = self.chi1, self.chi2
        eo1, eo2 = self._innovation(y1, gate), y2 - c2
        x1 = c1 + eo1
        phi = self.nn1.basis(c1, c2)
        nn1, nn2 = self.nn1.output(phi), self.nn2.output(phi)
        G1 = g1(c1)
        chi1_dot = self.RHO * c1 + mdl.f1(c1) + nn1 + self.d1 + _mv(G1, c2) + self.C1 * eo1
        chi2_dot = self.RHO * c2 + mdl.f2(c1, c2) + nn2 + self.d2 + _mv(self.g2, u) + self.C2 * eo2
        s_dot = self.kappa * gate * (y1 - self.s - c1) - self.s / self.FAULT_LEAK
        model1 = self.RHO * x1 + mdl.f1(x1) + nn1 + _mv(g1(x1), y2)
        model2 = self.RHO * y2 + mdl.f2(x1, y2) + nn2 + _mv(self.g2, u)
        eta1_dot = -self.IOTA * self.eta1 - self.IOTA * (self.IOTA * x1 + model1)
        eta2_dot = -self.IOTA * self.eta2 - self.IOTA * (self.IOTA * y2 + model2)
        xi1_dot = -self.TAU1 * self.xi1 + _mv(G1, self.xi2)
        xi2_dot = -self.TAU2 * self.xi2 + _mv(self.g2, u - self.tau)
        r = rows[:, None]
        self.chi1 = np.where(r, c1 + dt * chi1_dot, c1)
        self.chi2 = np.where(r, c2 + dt * chi2_dot, c2)
        self.s = np.where(r, self.s + dt * s_dot, self.s)
        self.eta1 = np.where(r, self.eta1 + dt * eta1_dot, self.eta1)
        self.eta2 = np.where(r, self.eta2 + dt * eta2_dot, self.eta2)
        if self.auxiliary:
            self.xi1 = np.where(r, self.xi1 + dt * xi1_dot, self.xi1)
            self.xi2 = np.where(r, self.xi2 + dt * xi2_dot, self.xi2)
        w1, w2 = self.nn1.weights.copy(), self.nn2.weights.copy()
        self.nn1.adapt(dt, phi, eo1)
        self.nn2.adapt(dt, phi, eo2)
        self.nn1.weights = np.where(r[..., None], self.nn1.weights, w1)
        self.nn2.weights = np.where(r[..., None], self.nn2.weights, w2)

    def act(self, m: Measurement) -> np.ndarray:
        start = self._restarts.take(m.first)
        u_last = np.asarray(m.last_input, dtype=float)
        self._propagate(u_last, ~start)
        y1, y2 = m.y[:, :3], m.y[:, 3:6]
        gate = self._gate_of(y1)
        rows = np.nonzero(start)[0]
        if rows.size:
            self.chi1[rows], self.chi2[rows] = y1[rows], y2[rows]
            self.s[rows] = 0.0
            self.eta1[rows] = -self.IOTA * y1[rows]  # d1_hat = 0
            self.eta2[rows] = -self.IOTA * y2[rows]  # d2_hat = 0
            self.xi1[rows] = self.xi2[rows] = self.delta[rows] = 0.0
            self.nn1.weights[rows] = self.nn2.weights[rows] = 0.0
        self._y1, self._y2, self._gate = y1.copy(), y2.copy(), gate
        mdl = self.model
        c1, c2 = self.chi1, self.chi2
        eo1, eo2 = self._innovation(y1, gate), y2 - c2
        x1 = c1 + eo1
        self.d1 = self.eta1 + self.IOTA * x1
        self.d2 = self.eta2 + self.IOTA * y2
        phi = self.nn1.basis(c1, c2)
        self.nn1_out, self.nn2_out = self.nn1.output(phi), self.nn2.output(phi)
        F1 = self.RHO * c1 + mdl.f1(c1) + self.nn1_out + self.d1
        F2 = self.RHO * c2 + mdl.f2(c1, c2) + self.nn2_out + self.d2
        ref = m.reference
        G1 = g1(c1)
        e1 = c1 - ref[:, 0] - self.xi1
        alpha_d = np.linalg.solve(G1, (-F1 - self.KE1 * e1 + ref[:, 1] - self.TAU1 * self.xi1 - self.C1 * eo1)[..., None])[..., 0]
        if rows.size:
            self.filter.start(start, alpha_d)
        alpha, alpha_dot = self.filter.step(self.dt, alpha_d)
        e2 = c2 - alpha - self.xi2
        robust = self.delta * np.tanh(e2 / self.EPS)
        v = -F2 - self.KE2 * e2 - np.einsum("nji,nj->ni", G1, e1) + alpha_dot - self.TAU2 * self.xi2 - self.C2 * eo2 - robust
        self.tau = _mv(self.g2_inv, v)
        self.delta = self.delta + self.dt * self.DELTA_GAIN * (e2 * np.tanh(e2 / self.EPS) - self.DELTA_LEAK * self.delta)
        return self.tau.copy()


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
        from uavgym.plants.fixed_wing import trim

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
