"""Atmospheric turbulence and gusts as batch-first effects: Dryden continuous turbulence and the 1-cosine
discrete gust (MIL-F-8785C, "Flying qualities of piloted airplanes", 1980, Sec. 3.7; MIL-HDBK-1797, 1997,
App. A). Velocities are gust components along the vehicle's body axes (m/s), to be subtracted from its
ground velocity to get the air-relative velocity; both effects work for any plant.

Each effect is split like :mod:`uavgym.effects.disturbances`: a frozen spec a scenario holds as data, and
a state with one row of drawn parameters per copy that follows :class:`uavgym.effects.protocol.Effect`:
``reset(rngs, rows)`` draws row ``i`` from generator ``i`` (so copy i of a vector env and a single env seeded
alike see the same wind), ``value(t, rows)`` is the gust, ``advance()`` moves the Dryden filters one control
period on (the 1-cosine gust is a function of time).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from uavgym.effects.disturbances import PerCopyParams, draw_amplitudes
from uavgym.validation import require_positive, require_scale_range

FOOT = 0.3048
"""m per ft."""
KNOT = 1852.0 / 3600.0
"""m/s per knot."""

HIGH_ALTITUDE_FT = (500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0,
                    75000.0, 80000.0)
"""Altitudes (ft) of the medium/high-altitude intensity table."""

HIGH_ALTITUDE_SIGMA_FT_S = {
    "light": (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    "moderate": (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),
    "severe": (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
}
"""Medium/high-altitude turbulence intensity sigma_u = sigma_v = sigma_w (ft/s) at the altitudes of
:data:`HIGH_ALTITUDE_FT`: the rows of MIL-F-8785C Fig. 7 (MIL-HDBK-1797 Fig. 266) for the probabilities of
exceedance 1e-2 (light), 1e-3 (moderate) and 1e-5 (severe), the severities those documents name. The
tabulated values are the figure's as transcribed in JSBSim's ``FGWinds.cpp`` (rows 3, 4 and 6 of its
seven-row table for 2e-1 ... 1e-6) and in the MathWorks Aerospace Blockset Dryden block. Between 1000 and
2000 ft the low- and high-altitude models are blended linearly (MathWorks' practice); the two do not meet
at the same sigma (MIL-F-8785C leaves that band to interpolation)."""

W20_KNOTS = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
"""Wind speed at 20 ft for the low-altitude model (MIL-F-8785C 3.7.2.3 / MIL-HDBK-1797): light 15 kt,
moderate 30 kt, severe 45 kt."""

HIGH_ALTITUDE_SCALE_FT = 1750.0
"""L_u = L_v = L_w (ft) above 2000 ft (MIL-F-8785C)."""


def dryden_scales(altitude: float, intensity: str) -> tuple[np.ndarray, np.ndarray]:
    """(sigma_u, sigma_v, sigma_w) (m/s) and (L_u, L_v, L_w) (m) of the MIL-F-8785C Dryden model.

    - below 1000 ft (low altitude, h in ft): L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2,
      sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4 (h clipped to >= 10 ft);
    - above 2000 ft: L = 1750 ft and sigma from :data:`HIGH_ALTITUDE_SIGMA_FT_S`, interpolated in altitude;
    - in between: both interpolated linearly between their values at 1000 and 2000 ft.

    :param altitude: height above ground (m), >= 0
    :param intensity: ``"light"``, ``"moderate"`` or ``"severe"``
    """
    if intensity not in W20_KNOTS:
        raise ValueError(f"intensity must be one of {sorted(W20_KNOTS)}, got {intensity!r}")
    if not (np.isfinite(altitude) and altitude >= 0):
        raise ValueError(f"altitude must be >= 0 m, got {altitude!r}")
    h_ft = altitude / FOOT

    def low(h: float) -> tuple[np.ndarray, np.ndarray]:
        h = max(h, 10.0)
        k = 0.177 + 0.000823 * h
        sw = 0.1 * W20_KNOTS[intensity] * KNOT
        su = sw / k**0.4
        lu = h / k**1.2 * FOOT
        return np.array([su, su, sw]), np.array([lu, lu, h * FOOT])

    def high(h: float) -> tuple[np.ndarray, np.ndarray]:
        s = float(np.interp(h, HIGH_ALTITUDE_FT, HIGH_ALTITUDE_SIGMA_FT_S[intensity])) * FOOT
        return np.full(3, s), np.full(3, HIGH_ALTITUDE_SCALE_FT * FOOT)

    if h_ft <= 1000.0:
        return low(h_ft)
    if h_ft >= 2000.0:
        return high(h_ft)
    w = (h_ft - 1000.0) / 1000.0
    (s0, l0), (s1, l1) = low(1000.0), high(2000.0)
    return (1 - w) * s0 + w * s1, (1 - w) * l0 + w * l1


def dryden_psd(omega: np.ndarray, sigma: float, scale: float, airspeed: float, longitudinal: bool) -> np.ndarray:
    """One-sided Dryden power spectral density (m^2/s^2 per rad/s) at temporal frequency omega (rad/s),
    MIL-F-8785C with Omega = omega / V (so that the integral over omega in [0, inf) is sigma^2):

        Phi_u(omega) = sigma^2 (2 L / (pi V)) / (1 + (L omega / V)^2)
        Phi_v(omega) = Phi_w(omega) = sigma^2 (L / (pi V)) (1 + 3 (L omega / V)^2) / (1 + (L omega / V)^2)^2
    """
    x = (scale * np.asarray(omega, dtype=float) / airspeed) ** 2
    if longitudinal:
        return sigma**2 * 2.0 * scale / (np.pi * airspeed) / (1.0 + x)
    return sigma**2 * scale / (np.pi * airspeed) * (1.0 + 3.0 * x) / (1.0 + x) ** 2


def _van_loan(A: np.ndarray, Bq: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, Q_d) of x_dot = A x + B n, n white with intensity q (Bq = B sqrt(q)): Phi = e^{A dt},
    Q_d = int_0^dt e^{A s} B q B^T e^{A^T s} ds (Van Loan, IEEE TAC 23(3), 1978)."""
    from scipy.linalg import expm

    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, Bq @ Bq.T, A.T
    E = expm(M * dt)
    Phi = E[n:, n:].T
    return Phi, Phi @ E[:n, n:]


@dataclass(frozen=True)
class DrydenTurbulence:
    """Dryden continuous turbulence (MIL-F-8785C, Sec. 3.7) along the body axes: the forming filters

        H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s)
        H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v / V) s) / (1 + (L_v / V) s)^2   (H_w alike)

    whose outputs have the spectra of :func:`dryden_psd` (Taylor's frozen field at the nominal airspeed V)
    and variance sigma^2 when driven by white noise of one-sided unit spectrum (MIL-F-8785C's convention,
    Phi_out = |H|^2), i.e. of two-sided intensity pi. Discretised exactly (:func:`_van_loan`): the sampled sequence has the
    continuous process's covariance at every lag, started from its stationary distribution at reset; the
    gust is held over each control period. ``sigma`` and ``scale`` override the table values.

    :param intensity: ``"light"``, ``"moderate"`` or ``"severe"`` (:func:`dryden_scales`)
    :param altitude: height above ground (m) for the scales
    :param airspeed: V (m/s) of the filters
    :param sigma: (sigma_u, sigma_v, sigma_w) (m/s) in place of the table's, or None
    :param scale: (L_u, L_v, L_w) (m) in place of the table's, or None
    :param sigma_scale: (lo, hi): each copy's sigmas are the nominal times U(lo, hi) (one factor per copy)
    """

    intensity: str = "moderate"
    altitude: float = 3000.0
    airspeed: float = 100.0
    sigma: tuple[float, float, float] | None = None
    scale: tuple[float, float, float] | None = None
    sigma_scale: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        dryden_scales(self.altitude, self.intensity)  # checks intensity and altitude
        require_positive("airspeed (m/s)", self.airspeed)
        if self.sigma is not None and (len(self.sigma) != 3 or np.any(np.asarray(self.sigma) < 0)):
            raise ValueError(f"sigma must be 3 values >= 0 (m/s), got {self.sigma!r}")
        if self.scale is not None and (len(self.scale) != 3 or np.any(~(np.asarray(self.scale) > 0))):
            raise ValueError(f"scale must be 3 values > 0 (m), got {self.scale!r}")
        require_scale_range("sigma_scale", self.sigma_scale)

    def scales(self) -> tuple[np.ndarray, np.ndarray]:
        """(sigma (3,) m/s, L (3,) m) in use."""
        s, L = dryden_scales(self.altitude, self.intensity)
        return (s if self.sigma is None else np.asarray(self.sigma, float),
                L if self.scale is None else np.asarray(self.scale, float))

    def discrete(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per axis the exact discretisation at period ``dt`` (s) of the unit-sigma filter: Phi (3, 2, 2),
        the Cholesky factor of Q_d (3, 2, 2) and the output row C (3, 2); the u axis uses the first state only.
        State form of sqrt(pi) H / sigma, driven by unit-intensity white noise n (T = L / V):
        u: x' = -x/T + sqrt(2 L / V) / T n, y = x; v, w: x1' = x2, x2' = -x1/T^2 - 2 x2/T + n,
        y = k (x1 + sqrt(3) T x2) / T^2, k = sqrt(L / V); each output has unit variance."""
        _, L = self.scales()
        V = self.airspeed
        Phi, chol, C = np.zeros((3, 2, 2)), np.zeros((3, 2, 2)), np.zeros((3, 2))
        for i in range(3):
            T = L[i] / V
            if i == 0:
                A = np.array([[-1.0 / T, 0.0], [0.0, -1.0]])
                B = np.array([[np.sqrt(2.0 * L[i] / V) / T], [0.0]])
                C[i] = [1.0, 0.0]
            else:
                A = np.array([[0.0, 1.0], [-1.0 / T**2, -2.0 / T]])
                B = np.array([[0.0], [1.0]])
                k = np.sqrt(L[i] / V)
                C[i] = [k / T**2, k * np.sqrt(3.0) / T]
            P, Q = _van_loan(A, B, dt)
            if i == 0:
                Q[1, 1] = 1.0 - P[1, 1] ** 2  # the unused second state: a unit-variance AR(1), never read
            Phi[i], chol[i] = P, np.linalg.cholesky(Q)
        return Phi, chol, C

    def stationary_cholesky(self) -> np.ndarray:
        """Cholesky factors (3, 2, 2) of each unit-sigma filter's stationary state covariance."""
        from scipy.linalg import solve_continuous_lyapunov

        _, L = self.scales()
        V = self.airspeed
        out = np.zeros((3, 2, 2))
        for i in range(3):
            T = L[i] / V
            if i == 0:
                out[i] = np.eye(2)  # the OU state of :meth:`discrete` has unit stationary variance
            else:
                A = np.array([[0.0, 1.0], [-1.0 / T**2, -2.0 / T]])
                P = solve_continuous_lyapunov(A, -np.array([[0.0, 0.0], [0.0, 1.0]]))
                out[i] = np.linalg.cholesky(P)
        return out


def dryden_filter(phi0, phi1, chol0, chol1, x0, x1, n0, n1):
    """One entry of one period of a Dryden filter (:meth:`DrydenTurbulence.discrete`), elementwise (floats or
    arrays): row j of x_{k+1} = Phi x_k + chol(Q_d) n_k,

        x_{k+1, j} = (Phi_j0 x_0 + Phi_j1 x_1) + (L_j0 n_0 + L_j1 n_1),

    ``phi0``, ``phi1`` = Phi_j0, Phi_j1, ``chol0``, ``chol1`` = L_j0, L_j1 (L = chol(Q_d)), the state x and
    the unit noise n of the period (the exact discretisation, Van Loan 1978; :func:`_van_loan`)."""
    return (phi0 * x0 + phi1 * x1) + (chol0 * n0 + chol1 * n1)


def dryden_output(sigma, c0, c1, x0, x1):
    """The gust (m/s) of one axis's Dryden filter state x, elementwise: sigma (C_0 x_0 + C_1 x_1), C the
    unit-sigma filter's output row (:meth:`DrydenTurbulence.discrete`) and sigma the axis's intensity (m/s)."""
    return sigma * (c0 * x0 + c1 * x1)


class DrydenTurbulenceState:
    """Per-copy Dryden filters of a :class:`DrydenTurbulence` for N copies, advanced once per control period.

    Each copy owns a generator seeded at reset from that copy's generator (one integer draw, then its sigma
    factor if randomised), and its filters start from their stationary distribution. Noise is drawn in
    blocks of :attr:`BLOCK` periods per copy.

    :param spec: the turbulence spec
    :param num_envs: copies N
    :param period: control period (s)
    """

    BLOCK = 256

    def __init__(self, spec: DrydenTurbulence, num_envs: int, period: float) -> None:
        self.spec, self.period = spec, period
        self.Phi, self.chol, self.C = spec.discrete(period)
        self.sigma0, _ = spec.scales()
        self.sigma = np.tile(self.sigma0, (num_envs, 1))
        self.state = np.zeros((num_envs, 3, 2))
        self.noise = np.zeros((num_envs, self.BLOCK, 3, 2))
        self.index = np.zeros(num_envs, dtype=np.int64)
        self.rngs: list[np.random.Generator | None] = [None] * num_envs
        self.rows = np.arange(num_envs)
        self._stationary = spec.stationary_cholesky()
        self._moved: np.ndarray | None = None

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """Restart the filters of copies ``rows`` from their stationary distribution, copy ``rows[j]``
        drawing from ``rngs[j]``."""
        for rng, row in zip(rngs, rows):
            child = np.random.default_rng(int(rng.integers(0, 2**63 - 1)))
            scale = rng.uniform(*self.spec.sigma_scale) if self.spec.sigma_scale != (1.0, 1.0) else 1.0
            self.sigma[row] = self.sigma0 * scale
            self.rngs[row] = child
            self.state[row] = np.einsum("aij,aj->ai", self._stationary, child.standard_normal((3, 2)))
            self.noise[row] = child.standard_normal((self.BLOCK, 3, 2))
            self.index[row] = 0

    def value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The gust (N, 3) (m/s) held over the period that starts at the copies' times ``t`` (of copies ``rows``
        only, if given): sigma_a (C_a . x_a) per axis a (:func:`dryden_output`;
        :class:`uavgym.effects.protocol.Effect`)."""
        gust = dryden_output(self.sigma, self.C[:, 0], self.C[:, 1], self.state[..., 0], self.state[..., 1])
        return gust if rows is None else gust[rows]

    def period_noise(self) -> np.ndarray:
        """The unit noise (N, 3, 2) that drives this control period of every filter."""
        return self.noise[self.rows, self.index]

    def compiled_period(self) -> tuple[np.ndarray, np.ndarray]:
        """For a compiled period that moves the filters itself (:func:`uavgym.kernels.fixed_wing_attitude.dryden_period`,
        the arithmetic of :meth:`advance`): this period's unit noise (N, 3, 2) and a new array (N, 3, 2) for the
        filter states after the period, which the next :meth:`advance` takes instead of computing them."""
        self._moved = np.empty_like(self.state)
        return self.period_noise(), self._moved

    def advance(self) -> None:
        """Move every filter one control period on (once per step, after :meth:`value`):
        x_{k+1} = Phi x_k + chol(Q_d) n_k per axis (:func:`dryden_filter`; or the states a compiled period wrote,
        :meth:`compiled_period`); then on to the next period's noise."""
        if self._moved is None:
            x, n, P, L = self.state[:, :, None], self.period_noise()[:, :, None], self.Phi, self.chol
            self.state = dryden_filter(P[..., 0], P[..., 1], L[..., 0], L[..., 1], x[..., 0], x[..., 1], n[..., 0],
                                       n[..., 1])
        else:
            self.state, self._moved = self._moved, None
        self.index += 1
        for row in np.nonzero(self.index >= self.BLOCK)[0]:
            self.noise[row] = self.rngs[row].standard_normal((self.BLOCK, 3, 2))
            self.index[row] = 0


class CalmTurbulence:
    """What a compiled kernel reads of the Dryden filters (the attributes and :meth:`compiled_period` of
    :class:`DrydenTurbulenceState`) in a scenario without turbulence: filters, states and sigmas of zeros, so
    the gust is 0 m/s and the states stay 0.

    :param num_envs: copies N
    """

    def __init__(self, num_envs: int) -> None:
        self.Phi, self.chol, self.C = np.zeros((3, 2, 2)), np.zeros((3, 2, 2)), np.zeros((3, 2))
        self.state, self.sigma = np.zeros((num_envs, 3, 2)), np.zeros((num_envs, 3))

    def compiled_period(self) -> tuple[np.ndarray, np.ndarray]:
        """The period's noise and the array for the states after it: the zero states both times (what a kernel
        writes into them, if it moves the calm filters at all, is zeros)."""
        return self.state, self.state


@dataclass(frozen=True)
class DiscreteGust:
    """The 1-cosine discrete gust (MIL-F-8785C, Sec. 3.7, "discrete gusts"), as one full up-and-down pulse
    per body axis (paper 001: "a gust lasting 5 seconds ... [30, 20, 10] m/s ... 1-cosine shape";
    the body axes are our choice, docs/MODELS.md, paper 001):

        w_g,i(t) = (A_i / 2) (1 - cos(2 pi (t - t0) / T))   for t0 <= t <= t0 + T, else 0.

    :param amplitude: peak A_i per body axis (u, v, w) (m/s), paper 001: (30, 20, 10)
    :param duration: T (s), paper 001: 5
    :param start: t0 (s). Ours: 5 s (the paper does not say when the gust comes)
    :param amplitude_scale: (lo, hi): each copy's amplitudes are the nominal times U(lo, hi), per axis, with
        a random sign when ``random_sign``
    :param start_range: (lo, hi): each copy's t0 is U(lo, hi) (s), or None for ``start``
    :param random_sign: draw each axis's sign (+-1) per copy
    """

    amplitude: tuple[float, float, float] = (30.0, 20.0, 10.0)
    duration: float = 5.0
    start: float = 5.0
    amplitude_scale: tuple[float, float] = (1.0, 1.0)
    start_range: tuple[float, float] | None = None
    random_sign: bool = False

    def __post_init__(self) -> None:
        if len(self.amplitude) != 3:
            raise ValueError(f"amplitude must have 3 entries (u, v, w) (m/s), got {self.amplitude!r}")
        require_positive("duration (s)", self.duration)
        require_scale_range("amplitude_scale", self.amplitude_scale)
        if self.start_range is not None and not (self.start_range[0] <= self.start_range[1]):
            raise ValueError(f"start_range must be (lo, hi) with lo <= hi, got {self.start_range!r}")

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's (A_u, A_v, A_w, t0), shape (4,)."""
        a = draw_amplitudes(self.amplitude, self.amplitude_scale, rng, self.random_sign)
        t0 = self.start if self.start_range is None else rng.uniform(*self.start_range)
        return np.concatenate([a, [t0]])


def gust_phase(t, start, duration):
    """(z, on) of the 1-cosine gust of :class:`DiscreteGust` at time t (s), elementwise: its phase
    z = (t - t0) / T and whether t is inside the pulse, 0 <= z <= 1 (start t0, duration T, s)."""
    z = (t - start) / duration
    return z, (z >= 0.0) & (z <= 1.0)


def gust_shape(z):
    """The 1-cosine shape (1 - cos(2 pi z)) / 2 at the phase z of :func:`gust_phase` inside the pulse
    (MIL-F-8785C, Sec. 3.7, discrete gusts), elementwise; the gust is its amplitude A times it."""
    return 0.5 * (1.0 - np.cos(2.0 * np.pi * z))


def gust_shape_rate(z, duration):
    """The time derivative (1/s) of :func:`gust_shape` inside the pulse, pi sin(2 pi z) / T, elementwise (T the
    duration, s); the gust's rate is its amplitude A times it."""
    return np.pi * np.sin(2.0 * np.pi * z) / duration


class DiscreteGustState(PerCopyParams):
    """Per-copy amplitudes and start times (A_u, A_v, A_w, t0) of a :class:`DiscreteGust`, evaluated
    batch-first."""

    def __init__(self, spec: DiscreteGust, num_envs: int) -> None:
        super().__init__(spec, np.concatenate([np.asarray(spec.amplitude, float), [spec.start]]), num_envs)

    def value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The gust (N, 3) (m/s) at the copies' times ``t`` (N,) (of copies ``rows`` only, ``t`` their times, if
        given; :class:`uavgym.effects.protocol.Effect`, a function of time)."""
        p = self.rows_params(rows)
        z, on = gust_phase(t, p[:, 3], self.spec.duration)
        return p[:, :3] * np.where(on, gust_shape(z), 0.0)[:, None]


def gust_kernel_args(gust: DiscreteGustState | None, num_envs: int) -> tuple[np.ndarray, float]:
    """What a compiled kernel reads of a 1-cosine gust: the per-copy (A_u, A_v, A_w, t0) (N, 4), updated in
    place by its resets, and the duration T (s); without a gust (``gust`` None), zero amplitudes from t0 = inf
    (never a pulse) and T = 1 s."""
    if gust is None:
        return np.tile([0.0, 0.0, 0.0, np.inf], (num_envs, 1)), 1.0
    return gust.params, gust.spec.duration
