"""Controllers for ``uavgym/QuadrotorDelay-v0`` (paper 002): the predictor + UDE expert and three rivals.

Paper: Sanz, Garcia, Zhong, Albertos, "Predictor-based control of a class of time-delay systems and its
application to quadrotors", IEEE Trans. Ind. Electron. 2017 (what we use of it and its status:
docs/MODELS.md, paper 002).

Every axis (roll, pitch, yaw, height; or the one axis of (35)) is designed as the double integrator (35),
``x = [position, rate]``, ``A = [[0, 1], [0, 0]]``, ``B = [0, b]``, as the paper does (Sec. IV-B, IV-D); the
coupling terms of (32), the gyroscopic term, gusts and loads are the lumped uncertainty w. All controllers see
only the :class:`uavgym.control.Measurement` (the delayed state y(t) = x(t - h2), the reference, the input
applied over the last period) and the env's :class:`~uavgym.scenarios.quadrotor_delay.DelayModel` (nominal b,
the delays they are told, omega_c and T_f). They are batch-first and per-channel vectorised.

The height channel's input is the thrust of (33): every controller computes the linear input
v = u_z cos(phi) cos(theta) - m g of the double integrator z_dd = v / m and applies
u_z = (v + m g) / (cos(phi) cos(theta)) with the measured angles (the paper's u = u_z cos(theta) cos(phi) and
constant d = m g, Sec. IV-A; we feed the nominal m g forward, so the UDE only sees the mass error).

- :class:`PredictorUDE`: the expert (Sec. III).
- :class:`OriginalUDE`: the UDE of [17] without the predictor, designed as if there were no delay.
- :class:`DelayPID`: the PID with set-point prefilter and the delay tuning rule of [37].
- :class:`SaturatedPD`: the bounded PD of [38], ``u = -sigma_b1(k_p x) - sigma_b2(k_d x_dot)``.
"""

from __future__ import annotations

import numpy as np

from uavgym.control import ControlSpec, Measurement, Restarts
from uavgym.effects.delay import DelayLine, delay_steps
from uavgym.effects.saturation import saturate
from uavgym.kernels import python_of
from uavgym.scenarios.quadrotor_delay import DelayModel
from uavgym.validation import require_positive

MIN_TILT_COSINE = 0.5
"""cos(phi) cos(theta) is clipped below at this in the thrust's tilt compensation (our choice)."""


def zoh_discretize(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(A_k, B_k) = (e^{A Ts}, int_0^Ts e^{A s} ds B): the exact zero-order-hold discretisation.

    Computed as the exponential of the block matrix [[A, B], [0, 0]] Ts (Van Loan, IEEE TAC 23(3), 1978).
    """
    from scipy.linalg import expm

    n, m = A.shape[0], B.shape[1]
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A, B
    E = expm(block * dt)
    return E[:n, :n], E[:n, n:]


def axis_matrices(b: float, omega_c: float) -> dict[str, np.ndarray]:
    """A, B of (35), A_m, B_m of (36), and F, M of (9) for one axis.

    (9): A - B F = A_m and B M = B_m, solved with the pseudo-inverse B^+ = [0, 1/b]:
    F = B^+ (A - A_m) = [omega_c^2 / b, 2 omega_c / b], M = B^+ B_m = omega_c^2 / b.
    """
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [b]])
    Am = np.array([[0.0, 1.0], [-omega_c**2, -2.0 * omega_c]])
    Bm = np.array([[0.0], [omega_c**2]])
    Bp = np.linalg.pinv(B)
    return {"A": A, "B": B, "Am": Am, "Bm": Bm, "Bp": Bp, "F": Bp @ (A - Am), "M": Bp @ Bm}


class DiscretePredictor:
    """The discrete-time predictor of paper 002, Sec. III-C, per channel (after [28]):

        x_hat_{k+d1} = A_k^d x_{k-d2} + sum_{j=0}^{d-1} A_k^{d-j-1} B_k u_{k+j-d},   d = d1 + d2

    with (A_k, B_k) the zero-order-hold discretisation of (A, B) at Ts and x_{k-d2} = y_k the measurement.
    It keeps the last d inputs; for a plant that is exactly (A, B) with no disturbance the prediction is
    exact (the predicted state is the one the plant will have d1 periods later).

    :param Ak: (m, n, n) per-channel A_k
    :param Bk: (m, n) per-channel B_k (one input per channel)
    :param steps: d per channel, shape (m,)
    :param num_envs: copies N
    """

    def __init__(self, Ak: np.ndarray, Bk: np.ndarray, steps: np.ndarray, num_envs: int) -> None:
        steps = np.asarray(steps, dtype=np.int64)
        m, n = Bk.shape
        self.steps = steps
        self.length = int(steps.max(initial=0))
        self.Phi = np.stack([np.linalg.matrix_power(Ak[c], int(steps[c])) for c in range(m)])  # A_k^d
        gamma = np.zeros((m, max(self.length, 1), n))
        for c in range(m):
            power = np.eye(n)
            for i in range(int(steps[c])):  # history slot i holds u_{k-1-i}: weight A_k^i B_k
                gamma[c, i] = power @ Bk[c]
                power = Ak[c] @ power
        self.Gamma = gamma
        self.history = np.zeros((num_envs, max(self.length, 1), m))

    def restart(self, rows: np.ndarray, value: np.ndarray | float = 0.0) -> None:
        """Fill the input history of copies ``rows`` (bool mask or indices) with ``value``."""
        self.history[rows] = np.asarray(value, dtype=float)[..., None, :] if np.ndim(value) else value

    def push(self, u_last: np.ndarray) -> None:
        """Record the input applied over the last period, u_{k-1} (N, m)."""
        if self.length == 0:
            return
        self.history = np.concatenate([u_last[:, None, :], self.history[:, :-1]], axis=1)

    def predict(self, y: np.ndarray) -> np.ndarray:
        """x_hat_{k+d1} (N, m, n) from the measured blocks y_k = x_{k-d2} (N, m, n)."""
        free = np.einsum("cij,ncj->nci", self.Phi, y)
        if self.length == 0:
            return free
        return free + np.einsum("cls,Nlc->Ncs", self.Gamma, self.history)


class _AxisController:
    """Common plumbing: per-channel blocks from the measurement, the linear input v of each axis, and the
    physical input (thrust tilt compensation and trim)."""

    def __init__(self, spec: ControlSpec, num_envs: int) -> None:
        if not isinstance(spec.model, DelayModel):
            raise TypeError(
                f"{type(self).__name__} controls uavgym/QuadrotorDelay-v0 (a DelayModel); got {type(spec.model).__name__}"
            )
        self.spec, self.num_envs, self.dt = spec, num_envs, float(spec.dt)
        model = spec.model
        self.model = model
        self.m = model.channels
        self.b = np.asarray(model.gain, dtype=float)
        self.trim = np.asarray(model.trim, dtype=float)
        self.pos_idx = np.asarray(model.position_index)
        self.rate_idx = np.asarray(model.rate_index)
        self.thrust = model.thrust_channel
        self.tilt = np.ones(num_envs)  # cos(phi) cos(theta) used for the last thrust command
        self._restarts = Restarts(num_envs)

    def reset(self, seed: int | None = None, mask: np.ndarray | None = None) -> None:
        """Restart all copies (or those where ``mask`` is True) at their next measurement."""
        self._restarts.request(mask)


    def _blocks(self, m: Measurement) -> tuple[np.ndarray, np.ndarray]:
        return m.y[:, self.pos_idx], m.y[:, self.rate_idx]

    def _physical(self, v: np.ndarray, m: Measurement) -> np.ndarray:
        """u from the linear inputs v (N, m): trim added; thrust divided by cos(phi) cos(theta)."""
        u = v + self.trim
        if self.thrust is not None:
            c = self.thrust
            self.tilt = np.maximum(np.cos(m.y[:, 0]) * np.cos(m.y[:, 1]), MIN_TILT_COSINE)
            u[:, c] = (v[:, c] + self.trim[c]) / self.tilt
        return u


class PredictorUDE(_AxisController):
    """Paper 002's expert: predictor + UDE (Sec. III, Fig. 2), per axis.

    Control law (8) with F, M from (9) (:func:`axis_matrices`)::

        u_k = -F x_hat_{k+d1} + M r_k + u_w,k

    - x_hat_{k+d1}: :class:`DiscretePredictor` (Sec. III-C) over the told delays d1 = h1/Ts, d2 = h2/Ts;
    - reference model (36): A_m = [[0, 1], [-omega_c^2, -2 omega_c]], B_m = [0, omega_c^2];
    - UDE (13)-(15) with the printed sign corrected (docs/MODELS.md, paper 002; the paper prints
      u_w = Delta_hat, but the closed loop (16)-(20) needs e = Delta(t) - Delta_hat(t - h), so
      u_w = -Delta_hat):

          Delta(t - h2) = B^+ [y_dot - A_m y - B_m r(t - h) - B u_w(t - h)]                   (13)
          Delta_hat = G_f Delta,  G_f = 1/(T_f s + 1)                                          (14)
          u_w(t) = -Delta_hat(t - h2)                                                          (15)

      Realised without differentiating y: with q = B^+ y and p = -B^+ A_m y - M r(t - h) - u_w(t - h),
      Delta_hat = G_f (s q + p) = (q - chi) / T_f, where chi = G_f (q - T_f p) is one first-order filter
      state per axis, discretised exactly at Ts with p held over the period:
      chi_{k+1} = a chi_k + (1 - a)(q_k - T_f p_k), a = exp(-Ts / T_f). At a start chi = q, so Delta_hat
      starts from zero ("the observer starts from zero", Sec. III-A).

    The histories r(t - h) and u_w(t - h) are :class:`uavgym.effects.delay.DelayLine` s over d = d1 + d2;
    before the start the reference history is the measured position (the plant at rest) and u_w is 0. The
    predictor's input history is the linear input actually applied (from ``Measurement.last_input``), and 0
    (trim) before the start. The arithmetic is written once, in
    :func:`baselines.kernels_quadrotor_delay.predictor_ude_act` (compiled, or its Python source with
    ``use_kernel = False`` or kernels off); the predictor, filter state and delay lines hold the state.

    :param spec: the env's control spec (``model`` a :class:`DelayModel`)
    :param num_envs: copies
    :param omega_c: reference-model bandwidth per channel (rad/s); default the scenario's
    :param filter_time: T_f per channel (s); default the scenario's
    """

    use_predictor = True

    def __init__(self, spec: ControlSpec, num_envs: int = 1, omega_c: np.ndarray | None = None,
                 filter_time: np.ndarray | None = None) -> None:
        super().__init__(spec, num_envs)
        model = self.model
        m = self.m
        self.omega_c = np.broadcast_to(np.asarray(model.omega_c if omega_c is None else omega_c, float), (m,)).copy()
        self.Tf = np.broadcast_to(np.asarray(model.filter_time if filter_time is None else filter_time, float), (m,)).copy()
        require_positive("omega_c (rad/s)", self.omega_c)
        require_positive("T_f (s)", self.Tf)
        if self.use_predictor:
            self.d1 = delay_steps(model.input_delay, self.dt)
            self.d2 = delay_steps(model.output_delay, self.dt)
        else:
            self.d1 = np.zeros(m, dtype=np.int64)
            self.d2 = np.zeros(m, dtype=np.int64)
        self.d = self.d1 + self.d2
        mats = [axis_matrices(self.b[c], self.omega_c[c]) for c in range(m)]
        self.F = np.stack([mt["F"][0] for mt in mats])  # (m, 2)
        self.M = np.array([mt["M"][0, 0] for mt in mats])
        disc = [zoh_discretize(mt["A"], mt["B"], self.dt) for mt in mats]
        Ak = np.stack([a for a, _ in disc])
        Bk = np.stack([bb[:, 0] for _, bb in disc])
        self.predictor = DiscretePredictor(Ak, Bk, self.d, num_envs)
        self.a = np.exp(-self.dt / self.Tf)
        self.chi = np.zeros((num_envs, m))
        self.u_w = np.zeros((num_envs, m))
        self.r_line = DelayLine(num_envs, m, self.d)
        self.uw_line = DelayLine(num_envs, m, self.d)
        self.prediction = np.zeros((num_envs, m, 2))
        self.use_kernel = True
        """Run :func:`baselines.kernels_quadrotor_delay.predictor_ude_act` compiled (True) or as its Python source
        (False): the same arithmetic."""
        from baselines.kernels_quadrotor_delay import NO_THRUST

        self._kernel_args = (
            self.pos_idx.astype(np.int64), self.rate_idx.astype(np.int64), self.b, self.trim,
            NO_THRUST if self.thrust is None else int(self.thrust), MIN_TILT_COSINE, self.omega_c, self.Tf, self.a,
            np.ascontiguousarray(self.F), np.ascontiguousarray(self.M, dtype=float), self.predictor.Phi,
            self.predictor.Gamma, self.predictor.length,
        )

    @property
    def disturbance_estimate(self) -> np.ndarray:
        """Delta_hat (N, m) at the last measurement (input units; acceleration / b for (35))."""
        return -self.u_w

    def act(self, m: Measurement) -> np.ndarray:
        """The physical input (N, m) for the measurement ``m`` (:func:`baselines.kernels_quadrotor_delay.predictor_ude_act`)."""
        from baselines.kernels_quadrotor_delay import predictor_ude_act

        n, ch = self.num_envs, self.m
        m.check_shapes(f"{type(self).__name__} ({ch} channels)", n, None, ch, ch)
        kernel = predictor_ude_act if self.use_kernel else python_of(predictor_ude_act)
        u = np.empty((n, ch))
        pred, r_line, w_line = self.predictor, self.r_line, self.uw_line
        kernel(np.ascontiguousarray(m.y, dtype=float), np.ascontiguousarray(m.reference, dtype=float),
               np.ascontiguousarray(m.last_input, dtype=float), np.asarray(m.first, dtype=bool),
               self._restarts.pending, *self._kernel_args, pred.history, self.chi, self.u_w, self.tilt,
               self.prediction, r_line.buffer, r_line.head, r_line.steps, w_line.buffer, w_line.head, w_line.steps, u)
        return u


class OriginalUDE(PredictorUDE):
    """The original UDE-based control of [17] (Zhong & Rees, IEEE TCST 12(2), 2004) that paper 002 compares
    with (Fig. 3, Fig. 11): the same reference model, filter and law (8), designed as if there were no delay
    (h = 0): no predictor (x_hat = y), and r(t), u_w(t) in place of r(t - h), u_w(t - h) in (13).
    """

    use_predictor = False


class DelayPID(_AxisController):
    """PID with set-point prefilter and the delay tuning rule paper 002 quotes from [37] (Fig. 4, Fig. 5):

        u(s) = K_c (1 + 1/(T_i s) + T_d s/(alpha T_d s + 1)) e(s),   e = F_r(s) r(s) - y(s),
        F_r(s) = 1/(T_i T_d s^2 + T_i s + 1),
        K_c = 0.12/(b h^2),  T_i = 8.51 h,  T_d = 2.87 h,  alpha = 0.1,

    with h = h1 + h2 the told delay of the axis. **Our reading of the garbled K_c**: the seed prints
    "0.1^2 / (b h)", dimensionally wrong for a double integrator (K_c b h^2 must be a number); rebuilt
    numerically, it reads 0.12/(b h^2) (docs/MODELS.md, paper 002: 0.01/(b h^2) is unstable; 0.12 is stable
    with ~5 % overshoot and goes unstable near +50 % delay error, as the paper says). The prefilter's
    denominator is our reading of the garbled F_r (the PID's own zeros, so the set-point response has no
    zero-induced overshoot).

    Discretised exactly at Ts with the error held over the period: the integral by the rectangle rule, the
    derivative filter and the prefilter by their zero-order-hold discretisations. No anti-windup (the paper
    gives none). At a start the prefilter sits at the measured position, so e starts at 0.

    :param spec: the env's control spec
    :param num_envs: copies
    :param delay: the delay per channel the rule is tuned for (s); default the told h1 + h2
    """

    KC, TI, TD, ALPHA = 0.12, 8.51, 2.87, 0.1

    def __init__(self, spec: ControlSpec, num_envs: int = 1, delay: np.ndarray | None = None) -> None:
        super().__init__(spec, num_envs)
        model = self.model
        h = np.asarray(model.input_delay, float) + np.asarray(model.output_delay, float) if delay is None else \
            np.broadcast_to(np.asarray(delay, float), (self.m,))
        if np.any(h <= 0):
            raise ValueError(f"the PID tuning rule of [37] needs a delay h > 0 on every channel, got {np.asarray(h).tolist()} s")
        self.h = h
        self.Kc = self.KC / (self.b * h**2)
        self.Ti = self.TI * h
        self.Td = self.TD * h
        tau = self.ALPHA * self.Td
        self.a_d = np.exp(-self.dt / tau)
        # prefilter states [rf, rf_dot]: rf_dd = (r - rf - T_i rf_dot) / (T_i T_d), ZOH-discretised per channel
        self.Pk, self.Qk = [], []
        for c in range(self.m):
            T2 = self.Ti[c] * self.Td[c]
            A = np.array([[0.0, 1.0], [-1.0 / T2, -self.Ti[c] / T2]])
            B = np.array([[0.0], [1.0 / T2]])
            Ak, Bk = zoh_discretize(A, B, self.dt)
            self.Pk.append(Ak)
            self.Qk.append(Bk[:, 0])
        self.Pk, self.Qk = np.stack(self.Pk), np.stack(self.Qk)
        n = num_envs
        self.prefilter = np.zeros((n, self.m, 2))
        self.integral = np.zeros((n, self.m))
        self.lowpass = np.zeros((n, self.m))

    def act(self, m: Measurement) -> np.ndarray:
        start = self._restarts.take(m.first)
        pos, _ = self._blocks(m)
        r = m.reference[:, 0]
        rows = np.nonzero(start)[0]
        if rows.size:
            self.prefilter[rows, :, 0] = pos[rows]
            self.prefilter[rows, :, 1] = 0.0
            self.integral[rows] = 0.0
            self.lowpass[rows] = 0.0
        e = self.prefilter[:, :, 0] - pos
        if rows.size:
            self.lowpass[rows] = e[rows]
        derivative = (e - self.lowpass) / self.ALPHA
        v = self.Kc * (e + self.integral / self.Ti + derivative)
        # advance the filters over the period
        self.integral = self.integral + self.dt * e
        self.lowpass = self.a_d * self.lowpass + (1.0 - self.a_d) * e
        self.prefilter = np.einsum("cij,ncj->nci", self.Pk, self.prefilter) + self.Qk[None] * r[:, :, None]
        return self._physical(v, m)


class SaturatedPD(_AxisController):
    """The bounded PD of [38] that paper 002 compares with in Fig. 8, per axis:

        u_x = -sigma_b1(k_p x) - sigma_b2(k_d x_dot),   sigma_b(s) = clip(s, -b, b),

    (:func:`uavgym.effects.saturation.saturate`), with x the measured tracking error, k_p = omega_c^2 and
    k_d = 2 omega_c, bounds b1 = 4, b2 = 5 for roll and pitch and 50, 60 for yaw (paper). **Our reading**: the
    bounds are in rad/s^2 of angular acceleration (with k_p = 25 a bound of 4 is reached at 0.16 rad), so the
    torque is the bounded acceleration divided by the nominal b; for the height, whose bounds the paper does
    not give, and for the ``siso`` axis we use the roll bounds (4, 5) (**our choice**; m/s^2 for the height).
    It acts on the delayed measurement (it knows nothing of the delay).

    :param spec: the env's control spec
    :param num_envs: copies
    :param bounds: (b1, b2) per channel; default the paper's
    """

    PAPER_BOUNDS = {"phi": (4.0, 5.0), "theta": (4.0, 5.0), "psi": (50.0, 60.0), "z": (4.0, 5.0), "y": (4.0, 5.0)}

    def __init__(self, spec: ControlSpec, num_envs: int = 1, bounds: np.ndarray | None = None) -> None:
        super().__init__(spec, num_envs)
        names = spec.model.params.axis_names
        bounds = np.array([self.PAPER_BOUNDS[a] for a in names]) if bounds is None else np.asarray(bounds, float)
        if bounds.shape != (self.m, 2) or np.any(bounds <= 0):
            raise ValueError(f"bounds must be (m, 2) positive numbers, got {bounds.tolist()}")
        self.bounds = bounds
        wc = np.asarray(spec.model.omega_c, dtype=float)
        self.kp, self.kd = wc**2, 2.0 * wc

    def act(self, m: Measurement) -> np.ndarray:
        self._restarts.take(m.first)
        pos, vel = self._blocks(m)
        e = pos - m.reference[:, 0]
        e_dot = vel - m.reference[:, 1]
        accel = -saturate(self.kp * e, self.bounds[:, 0]) - saturate(self.kd * e_dot, self.bounds[:, 1])
        return self._physical(accel / self.b, m)


def reference_model_response(reference: np.ndarray, omega_c: float, dt: float, delay: int,
                             x0: float = 0.0) -> np.ndarray:
    """Positions of the reference model (36)/(7), x_m_dot = A_m x_m + B_m r(t - h1), at the control instants.

    The reference is held over each period (as the env holds it), so the exact discretisation gives x_m at
    every instant; the model starts at rest at ``x0`` with r = x0 before t = 0.

    :param reference: r_k at the control instants, shape (K,)
    :param omega_c: bandwidth (rad/s)
    :param dt: Ts (s)
    :param delay: d1 (periods) of r(t - h1)
    """
    mats = axis_matrices(1.0, omega_c)
    Phi, Gam = zoh_discretize(mats["Am"], mats["Bm"], dt)
    r = np.concatenate([np.full(delay, x0), np.asarray(reference, float)])[: len(reference)]
    x = np.array([x0, 0.0])
    out = np.empty(len(reference))
    for k, rk in enumerate(r):
        out[k] = x[0]
        x = Phi @ x + Gam[:, 0] * rk
    return out
