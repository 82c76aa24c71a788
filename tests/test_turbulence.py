"""Dryden turbulence (MIL-F-8785C) and the 1-cosine gust: statistics against the specification, seeding."""

import dataclasses

import numpy as np
import pytest
from scipy import signal

from uavgym.effects.turbulence import (
    FOOT, DiscreteGust, DiscreteGustState, DrydenTurbulence, DrydenTurbulenceState, dryden_psd, dryden_scales,
)


def _run(spec, copies, steps, dt, seed0=0):
    state = DrydenTurbulenceState(spec, copies, dt)
    state.reset([np.random.default_rng(seed0 + i) for i in range(copies)], range(copies))
    out = np.empty((steps, copies, 3))
    for k in range(steps):
        out[k] = state.value(np.full(copies, k * dt))
        state.advance()
    return out


def test_scales_follow_the_specification():
    sigma, L = dryden_scales(3000.0, "moderate")
    # above 2000 ft: L = 1750 ft on every axis, sigma interpolated in the table between 7500 and 15000 ft
    np.testing.assert_allclose(L, 1750 * FOOT)
    h = 3000.0 / FOOT
    np.testing.assert_allclose(sigma, (10.1 + (8.0 - 10.1) * (h - 7500) / 7500) * FOOT)  # the 1e-3 row
    # low altitude, 100 m: L_w = h, sigma_w = 0.1 W20 (30 kt moderate), sigma_u = sigma_w / (0.177 + 0.000823 h)^0.4
    sigma, L = dryden_scales(100.0, "moderate")
    h = 100.0 / FOOT
    assert L[2] == pytest.approx(100.0)
    assert sigma[2] == pytest.approx(0.1 * 30 * 1852 / 3600)
    assert sigma[0] == pytest.approx(sigma[2] / (0.177 + 0.000823 * h) ** 0.4)
    # severity orders the intensities, and the 1000-2000 ft blend is continuous at both ends
    s = [dryden_scales(3000.0, i)[0][0] for i in ("light", "moderate", "severe")]
    assert s[0] < s[1] < s[2]
    for ft in (1000.0, 2000.0):
        below, above = dryden_scales(ft * FOOT - 1e-6, "severe"), dryden_scales(ft * FOOT + 1e-6, "severe")
        np.testing.assert_allclose(below[0], above[0], rtol=1e-6)
        np.testing.assert_allclose(below[1], above[1], rtol=1e-6)
    with pytest.raises(ValueError, match="intensity"):
        dryden_scales(100.0, "extreme")
    with pytest.raises(ValueError, match="altitude"):
        DrydenTurbulence(altitude=-5.0)


def test_variance_autocorrelation_and_spectrum_match_the_dryden_specification():
    # many copies instead of one very long series: 400 x 2048 samples at 10 ms
    spec = DrydenTurbulence("severe", altitude=3000.0, airspeed=100.0)
    dt = 0.01
    out = _run(spec, 400, 2048, dt)
    sigma, L = spec.scales()
    V = spec.airspeed
    # variance: 0.82 M samples per axis, correlation time L/V ~ 5 s -> about 1.5 % standard error
    np.testing.assert_allclose(out.reshape(-1, 3).std(axis=0), sigma, rtol=0.05)
    # autocorrelation (exact at every lag for the exact discretisation): R_u = s^2 e^(-V tau / L),
    # R_v = R_w = s^2 e^(-V tau / L) (1 - V tau / (2 L))
    for lag in (50, 200, 500):
        tau = lag * dt
        r = np.mean(out[lag:] * out[:-lag], axis=(0, 1))
        x = V * tau / L
        expected = sigma**2 * np.exp(-x) * np.array([1.0, 1.0 - x[1] / 2, 1.0 - x[2] / 2])
        np.testing.assert_allclose(r, expected, atol=0.06 * sigma.max() ** 2)
    # spectrum: Welch one-sided PSD per Hz -> per rad/s, against Phi(omega) on 1.5 to 50 rad/s
    f, P = signal.welch(out, fs=1.0 / dt, axis=0, nperseg=2048)
    P = P.mean(axis=1) / (2 * np.pi)
    w = 2 * np.pi * f
    band = (w > 1.5) & (w < 50.0)
    for axis in range(3):
        ratio = P[band, axis] / dryden_psd(w[band], sigma[axis], L[axis], V, axis == 0)
        assert abs(np.mean(ratio) - 1.0) < 0.05, (axis, np.mean(ratio))
        assert np.all(np.abs(ratio - 1.0) < 0.3), (axis, ratio.min(), ratio.max())
    # the lateral axes have the Dryden v/w shape, not the longitudinal one: Phi_v / Phi_u at 10 rad/s
    k = np.argmin(np.abs(w - 10.0))
    measured = P[k - 3:k + 4, 1].mean() / P[k - 3:k + 4, 0].mean()
    theory = dryden_psd(w[k], 1, L[1], V, False) / dryden_psd(w[k], 1, L[0], V, True)
    assert measured == pytest.approx(theory, rel=0.1)
    assert theory > 1.4  # (~1.5 at high frequency): the test can tell the two shapes apart


def test_turbulence_seeding_and_sigma_scale():
    spec = DrydenTurbulence("light", sigma_scale=(0.0, 2.0))
    a = _run(spec, 3, 50, 0.01, seed0=5)
    b = _run(spec, 3, 50, 0.01, seed0=5)
    assert a.tobytes() == b.tobytes()
    one = _run(spec, 1, 50, 0.01, seed0=6)
    np.testing.assert_array_equal(one[:, 0], a[:, 1])  # copy i drew from generator i only
    assert not np.allclose(a[:, 0], a[:, 1])


def test_one_minus_cosine_gust():
    spec = DiscreteGust(amplitude=(30.0, 20.0, 10.0), duration=5.0, start=5.0)
    g = DiscreteGustState(spec, 1)
    t = np.array([0.0, 5.0, 7.5, 10.0, 10.01, 6.25])
    out = np.concatenate([g.value(t[i:i + 1]) for i in range(len(t))])
    np.testing.assert_allclose(out[[0, 1, 3, 4]], 0.0, atol=1e-12)
    np.testing.assert_allclose(out[2], [30.0, 20.0, 10.0])  # the peak in the middle
    np.testing.assert_allclose(out[5], 0.5 * np.array([30.0, 20.0, 10.0]))  # (1 - cos(pi/2)) / 2 = 1/2
    rnd = DiscreteGustState(dataclasses.replace(spec, amplitude_scale=(0.5, 1.0), random_sign=True, start_range=(1.0, 2.0)), 2)
    rnd.reset([np.random.default_rng(0), np.random.default_rng(1)], [0, 1])
    assert np.all((rnd.params[:, 3] >= 1.0) & (rnd.params[:, 3] <= 2.0))
    assert np.all(np.abs(rnd.params[:, :3]) <= np.array([30.0, 20.0, 10.0]) + 1e-12)
    with pytest.raises(ValueError, match="duration"):
        DiscreteGust(duration=0.0)


def test_the_kernels_period_of_the_filters_is_advance_bit_for_bit():
    """The states a compiled period writes (compiled_period) are what advance() computes, and the kernel's gust
    of them is value()."""
    from uavgym.kernels import fixed_wing_attitude as kernel

    spec = DrydenTurbulence("severe", altitude=300.0, airspeed=90.0, sigma_scale=(0.5, 1.5))
    numpy_, compiled = DrydenTurbulenceState(spec, 4, 0.01), DrydenTurbulenceState(spec, 4, 0.01)
    for state in (numpy_, compiled):
        state.reset([np.random.default_rng(i) for i in range(4)], range(4))
    gust = np.empty(3)
    for k in range(2 * DrydenTurbulenceState.BLOCK + 3):  # through two refills of the noise blocks
        numpy_.advance()
        noise, after = compiled.compiled_period()
        for i in range(4):
            kernel.dryden_period(i, compiled.state, noise, compiled.Phi, compiled.chol, after)
        compiled.advance()
        assert compiled.state.tobytes() == numpy_.state.tobytes()
        t = np.full(4, (k + 1) * 0.01)
        for i in range(4):
            kernel.dryden_gust(i, compiled.state, compiled.sigma, compiled.C, gust)
            assert gust.tobytes() == numpy_.value(t)[i].tobytes()


def test_gust_turbulence_and_fault_follow_the_effect_protocol():
    from uavgym.effects.faults import ErfSensorFault, ErfSensorFaultState
    from uavgym.effects.protocol import Effect

    n, rows = 5, np.array([3, 1])
    rngs = [np.random.default_rng(i) for i in range(n)]
    t = np.linspace(0.0, 9.0, n)
    effects = (DiscreteGustState(DiscreteGust(amplitude_scale=(0.5, 1.5), start_range=(0.0, 5.0)), n),
               DrydenTurbulenceState(DrydenTurbulence(sigma_scale=(0.5, 1.5)), n, 0.01),
               ErfSensorFaultState(ErfSensorFault(amplitude_scale=(0.0, 2.0), random_sign=True), n))
    for effect in effects:
        assert isinstance(effect, Effect)
        effect.reset(rngs, range(n))
        before = effect.value(t)
        assert np.ptp(before[:, 0]) > 0  # every copy drew its own
        np.testing.assert_array_equal(effect.value(t[rows], rows), before[rows])
        effect.advance()
        moves = isinstance(effect, DrydenTurbulenceState)  # a filter; the gust and the fault are functions of time
        assert np.array_equal(effect.value(t), before) != moves

