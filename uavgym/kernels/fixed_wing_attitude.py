"""Kernel of the fixed-wing env: its whole control period, one copy at a time, compiled with numba.

The physics is not written here. The elementwise functions of :mod:`uavgym.plants.fixed_wing_attitude`
(:func:`~uavgym.plants.fixed_wing_attitude.relative_wind`, :func:`~uavgym.plants.fixed_wing_attitude.wind_axis_angles`,
:func:`~uavgym.plants.fixed_wing_attitude.throttle`, :func:`~uavgym.plants.fixed_wing_attitude.rates`,
:func:`~uavgym.plants.fixed_wing_attitude.isa_density`) and of :mod:`uavgym.plants.fixed_wing_attitude_model` (the nominal
model's ``*_terms``) are compiled for one copy as they stand (:func:`uavgym.kernels.per_copy`: this module calls
them as ``plant.rates``, ``model.f1_terms``, ...); numpy runs the same functions on batches. So are
the effects' (:mod:`uavgym.effects`: the 1-cosine gust, d2's sinusoids and step, the erf sensor fault, one
period of the Dryden filters and their gust), which their numpy states run on batches. What this module adds,
per copy: the effects summed into the forcing, the right-hand side and the forcing of the one RK4 of the kernels
(:data:`rk4`, :func:`uavgym.kernels.rk4.make_rk4`: the arithmetic of :func:`uavgym.integrators.integrate_zoh`, with
the 1-cosine gust and d2 at each stage's time and the Dryden gust held), the truth (with chi1_dot by the chain
rule, :func:`~uavgym.plants.fixed_wing_attitude.wind_angle_rates`) and the measurement, the termination code
and the observation (:class:`uavgym.envs.fixed_wing_attitude.FixedWingAttitudeBatch` says what each is).

Every function is made by :func:`uavgym.kernels.njit`: compiled with kernels on, the very same functions run
as Python with kernels off (``UAVGYM_NUMBA=0`` or no numba), so there is one path and one source. The
saturation is :func:`uavgym.kernels.scalar.clip`.
``tests/test_fixed_wing_attitude.py`` compares the compiled run with the Python run, and :data:`rk4` with
:func:`uavgym.integrators.integrate_zoh` over :func:`uavgym.plants.fixed_wing_attitude.derivatives`.
"""

from __future__ import annotations

import math

import numpy as np

from uavgym.effects import disturbances as _disturbances
from uavgym.effects import faults as _faults
from uavgym.effects import turbulence as _turbulence
from uavgym.kernels import enabled, libm, njit, per_copy
from uavgym.kernels.rk4 import make_rk4
from uavgym.kernels.scalar import clip
from uavgym.plants import fixed_wing_attitude as _plant
from uavgym.plants import fixed_wing_attitude_model as _model

_inline = njit(inline=True)
plant, model = per_copy(_plant), per_copy(_model)
"""The plant's and the controllers' model's elementwise functions, compiled per copy."""
disturbances, faults, turbulence = per_copy(_disturbances), per_copy(_faults), per_copy(_turbulence)
"""The effects' elementwise functions, compiled per copy."""

if enabled():
    from numba.extending import overload

    @overload(_faults.erf)
    def _compiled_erf(x):
        """Compiled, :func:`uavgym.effects.faults.erf` of a float is :func:`math.erf` (what it computes in numpy)."""
        return lambda x: math.erf(x)

TRUTH_SIZE = 37
"""Length of one copy's row written by :func:`observe`."""

STATE_SIZE = 12
"""Length of one copy's state (:func:`uavgym.plants.fixed_wing_attitude.derivatives`)."""

FORCING_SIZE = 6
"""Length of one copy's forcing ``w`` (:func:`effects_at`): the body-axis gust (3, m/s), then d2 (3, rad/s^2)."""


# Copies are addressed by their row in the batch arrays; the forcing ``E`` (:data:`FORCING_SIZE`,) is scratch.
# Every per-copy function is inlined into the batch loops that call it (``njit(inline=True)``: a compiled call
# would cost an atomic reference-count update per array argument, more than the arithmetic).


@_inline
def derivatives(x, E, out, i, args):
    """:func:`uavgym.plants.fixed_wing_attitude.derivatives` (autothrottle thrust) of copy ``i``'s state ``x``
    (12,) under the forcing ``E`` (gust ``E[0:3]``, d2 ``E[3:6]``; :func:`effects_at`) into ``out`` (12,), in the
    form of :func:`uavgym.kernels.rk4.make_rk4`. ``args`` = ``(moment, P, K, Ji)``: the moment ``moment[i]``
    (3,), the airframe's :func:`~uavgym.plants.fixed_wing_attitude.aero_constants` /
    :func:`~uavgym.plants.fixed_wing_attitude.throttle_constants`, ``Ji`` = J^-1. Returns what it computed on
    the way: the air data (:func:`~uavgym.plants.fixed_wing_attitude.relative_wind`: V_a, alpha, beta and their
    cosines and sines) and (sin phi, cos phi, sin theta, cos theta)."""
    moment, P, K, Ji = args
    phi, theta = x[6], x[7]
    air = plant.relative_wind(x[3], x[4], x[5], E[0], E[1], E[2])
    va, alpha, beta, ca, sa, cb, sb = air
    r = plant.rates(x[3], x[4], x[5], phi, theta, x[8], x[9], x[10], x[11], moment[i, 0], moment[i, 1],
                    moment[i, 2], E[3], E[4], E[5], va, alpha, beta, ca, sa, cb, sb, plant.throttle(va, K),
                    plant.isa_density(-x[2]), P, Ji)
    for c in range(12):
        out[c] = r[c]
    return air, (np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta))


@_inline
def effects_at(s, E, i, args):
    """The forcing ``E`` (:data:`FORCING_SIZE`,) of copy ``i`` at time ``s`` (s), in the form of
    :func:`uavgym.kernels.rk4.make_rk4`: the body-axis gust ``E[0:3]`` (m/s), the held Dryden gust ``wind`` (3,)
    plus the 1-cosine gust (``gust[i]`` = (A_u, A_v, A_w, t0), T = ``duration``;
    :func:`uavgym.effects.turbulence.gust_shape`), and paper 001's d2 ``E[3:6]`` (rad/s^2), the sum of the
    sinusoids ``sines[i]`` (S, 3, 3) (rows amplitude, frequency, phase;
    :func:`uavgym.effects.disturbances.sinusoid`) plus the steps ``steps[i]`` from the instants ``step_time`` on
    (:func:`uavgym.effects.disturbances.step_value`) when ``has_step``. ``args`` = ``(wind, gust, duration, sines,
    steps, step_time, has_step)``."""
    wind, gust, duration, sines, steps, step_time, has_step = args
    z, on = turbulence.gust_phase(s, gust[i, 3], duration)
    shape = turbulence.gust_shape(z) if on else 0.0
    for k in range(3):
        E[k] = wind[k] + gust[i, k] * shape
        total = 0.0
        for j in range(sines.shape[1]):
            total = total + disturbances.sinusoid(sines[i, j, 0, k], sines[i, j, 1, k], sines[i, j, 2, k], s)
        E[3 + k] = total + disturbances.step_value(steps[i, k], step_time[k], s) if has_step else total


rk4 = make_rk4(derivatives, STATE_SIZE, effects_at)
"""One control period of one copy: ``substeps`` RK4 steps with the moment and the Dryden gust held, the
1-cosine gust and d2 at each stage's time (:func:`uavgym.kernels.rk4.make_rk4` of :func:`derivatives` and
:func:`effects_at`)."""


@_inline
def dryden_period(i, state, noise, Phi, chol, out):
    """One control period of copy ``i``'s Dryden filters (:func:`uavgym.effects.turbulence.dryden_filter`, the
    arithmetic of :meth:`uavgym.effects.turbulence.DrydenTurbulenceState.advance`): states ``state`` (N, 3, 2)
    into ``out``, unit noise ``noise`` (N, 3, 2), per axis Phi ``Phi`` and chol(Q_d) ``chol`` (3, 2, 2)."""
    for a in range(3):
        for j in range(2):
            out[i, a, j] = turbulence.dryden_filter(Phi[a, j, 0], Phi[a, j, 1], chol[a, j, 0], chol[a, j, 1],
                                                    state[i, a, 0], state[i, a, 1], noise[i, a, 0], noise[i, a, 1])


@_inline
def dryden_gust(i, state, sigma, C, wind):
    """The Dryden gust ``wind`` (3,) (m/s) of copy ``i``'s filter states (N, 3, 2), sigma ``sigma[i]``, output rows
    ``C`` (3, 2) (:func:`uavgym.effects.turbulence.dryden_output`, as
    :meth:`uavgym.effects.turbulence.DrydenTurbulenceState.value`)."""
    for a in range(3):
        wind[a] = turbulence.dryden_output(sigma[i, a], C[a, 0], C[a, 1], state[i, a, 0], state[i, a, 1])


@_inline
def observe(x, i, t, reference, forcing_args, rhs_args, fault, noise, effects, airframes, xdot, E, out):
    """Truth and measurement of copy ``i`` at time ``t`` (s), state ``x[i]``, reference chi1d = ``reference[i, 0]``
    (its :meth:`~uavgym.envs.fixed_wing_attitude.FixedWingAttitudeBatch.truth` and
    :meth:`~uavgym.envs.fixed_wing_attitude.FixedWingAttitudeBatch.measurement`).

    ``forcing_args`` those of :func:`effects_at` (the Dryden gust held now), ``rhs_args`` = ``(u, P, K, Ji)`` those
    of :func:`derivatives` (the input ``u[i]`` held); ``fault[i]`` (3,) the erf fault's amplitudes
    (:func:`uavgym.effects.faults.erf_fault`); ``noise[i]`` (6,) the measurement noise now; ``effects`` those of
    :func:`step` (the fault's rates and onset, the output limits) and ``airframes`` those of :func:`step` (of which
    P0, C0 and (V_0, rho_0, T_0) are the controllers' model,
    :class:`~uavgym.plants.fixed_wing_attitude_model.FixedWingModel`); ``xdot`` (12,) and
    ``E`` (:data:`FORCING_SIZE`,) scratch. Writes ``out[i]``
    (:data:`TRUTH_SIZE`,): chi1 (3), airspeed, gust (3), d2 injected (3), fault s (3), measured attitude
    sat1(chi1 + s) (3), d1 (3), lumped d2 (3), y = [sat1(chi1 + n1 + s), chi2 + n2] (6), 1.0 where
    chi1 + s is at its output limit (3), else 0.0, the tracking error chi1 - chi1d (3) and chi1d (3).

    The lumped disturbances: d1 = chi1_dot - f1_0(chi1) - g1(chi1) chi2 and
    d2 = chi2_dot - f2_0(chi1, chi2) - g2 u, chi1_dot along x_dot by the chain rule
    (:func:`uavgym.plants.fixed_wing_attitude.wind_angle_rates`; the rate of the 1-cosine gust,
    :func:`uavgym.effects.turbulence.gust_shape_rate`, the Dryden gust being held).
    """
    gust, duration, u = forcing_args[1], forcing_args[2], rhs_args[0]
    _, _, _, fault_rate, fault_start, output_limit, _, _ = effects
    _, _, _, P0, C0, nominal = airframes
    effects_at(t, E, i, forcing_args)
    for k in range(3):
        out[i, 4 + k], out[i, 7 + k] = E[k], E[3 + k]
    (va, alpha, beta, ca, sa, cb, sb), (sf, cf, st, ct) = derivatives(x[i], E, xdot, i, rhs_args)
    mu, _ = plant.wind_axis_angles(ca, sa, cb, sb, sf, cf, st, ct)
    out[i, 0], out[i, 1], out[i, 2], out[i, 3] = alpha, beta, mu, va
    z, on = turbulence.gust_phase(t, gust[i, 3], duration)
    rate = turbulence.gust_shape_rate(z, duration) if on else 0.0
    gu, gv, gw = gust[i, 0] * rate, gust[i, 1] * rate, gust[i, 2] * rate
    chi1_dot = plant.wind_angle_rates(x[i, 3] - E[0], x[i, 4] - E[1], x[i, 5] - E[2], xdot[3] - gu, xdot[4] - gv,
                                      xdot[5] - gw, va, ca, sa, cb, sb, sf, cf, st, ct, xdot[6], xdot[7])
    pr, qr, rr = x[i, 9], x[i, 10], x[i, 11]
    f1 = model.f1_terms(alpha, beta, mu, nominal[0], nominal[1], nominal[2], 0.0, P0)
    g00, g02, g10, g12, g20, g22 = model.g1_terms(alpha, beta)
    # g1 chi2 and g2 u as full matrix products, zero and unit entries included (as g1(chi1) @ chi2 and g2 @ u)
    g1chi2 = ((g00 * pr + 1.0 * qr) + g02 * rr, (g10 * pr + 0.0 * qr) + g12 * rr, (g20 * pr + 0.0 * qr) + g22 * rr)
    La, Ma, Na = model.aero_moment_terms(alpha, beta, pr, qr, rr, nominal[0], nominal[1], P0)
    f2 = model.f2_terms(pr, qr, rr, La, Ma, Na, C0)
    u0, u1, u2 = u[i, 0], u[i, 1], u[i, 2]
    g2u = ((C0[2] * u0 + 0.0 * u1) + C0[3] * u2, (0.0 * u0 + C0[6] * u1) + 0.0 * u2,
           (C0[3] * u0 + 0.0 * u1) + C0[8] * u2)
    for k in range(3):
        s = faults.erf_fault(fault[i, k], fault_rate[k], fault_start, t)
        out[i, 10 + k] = s
        seen = out[i, k] + s
        out[i, 13 + k] = clip(seen, output_limit[k])
        out[i, 28 + k] = 1.0 if abs(seen) >= output_limit[k] else 0.0
        out[i, 31 + k] = out[i, k] - reference[i, 0, k]
        out[i, 34 + k] = reference[i, 0, k]
        out[i, 16 + k] = (chi1_dot[k] - f1[k]) - g1chi2[k]
        out[i, 19 + k] = (xdot[9 + k] - f2[k]) - g2u[k]
        out[i, 22 + k] = clip((out[i, k] + noise[i, k]) + s, output_limit[k])
        out[i, 25 + k] = x[i, 9 + k] + noise[i, 3 + k]


@njit
def observe_batch(x, u, t, reference, dryden_state, dryden_sigma, gust, sines, steps, fault, noise, out, effects,
                  airframes):
    """:func:`observe` of every copy into ``out`` (N, :data:`TRUTH_SIZE`), the Dryden gust held now from the
    filter states (:func:`dryden_gust`): the per-copy arrays (leading N) first, then the constants ``effects``
    and ``airframes`` of :func:`step`."""
    xdot, E, wind = np.empty(STATE_SIZE), np.empty(FORCING_SIZE), np.empty(3)
    duration, step_time, has_step, _, _, _, (_, _, C), _ = effects
    P, K, Ji, _, _, _ = airframes
    forcing_args, rhs_args = (wind, gust, duration, sines, steps, step_time, has_step), (u, P, K, Ji)
    for i in range(x.shape[0]):
        dryden_gust(i, dryden_state, dryden_sigma, C, wind)
        observe(x, i, t[i], reference, forcing_args, rhs_args, fault, noise, effects, airframes, xdot, E, out)


@_inline
def observation(y, i, col, reference, last_input, input_low, input_high, obs_scale, fine_scale, out):
    """The float32 observation ``out[i]`` (18,) of copy ``i``'s measurement y = ``y[i, col:col + 6]``:
    [y, chi1d, y_1 - chi1d] / ``obs_scale`` (12), the last input ``last_input[i]`` mapped onto [-1, 1] from
    [``input_low``, ``input_high``] (:meth:`uavgym.control.ControlSpec.normalize`),
    asinh((y_1 - chi1d) / ``fine_scale``) (:func:`uavgym.scaling.fine_error`); chi1d = ``reference[i, 0]``."""
    for k in range(3):
        seen = y[i, col + k] - reference[i, 0, k]
        out[i, k] = np.float32(y[i, col + k] / obs_scale[k])
        out[i, 3 + k] = np.float32(y[i, col + 3 + k] / obs_scale[3 + k])
        out[i, 6 + k] = np.float32(reference[i, 0, k] / obs_scale[6 + k])
        out[i, 9 + k] = np.float32(seen / obs_scale[9 + k])
        out[i, 12 + k] = np.float32(2.0 * (last_input[i, k] - input_low[k]) / (input_high[k] - input_low[k]) - 1.0)
        out[i, 15 + k] = np.float32(np.arcsinh(seen / fine_scale[k]))


@njit
def observation_batch(y, reference, last_input, input_low, input_high, obs_scale, fine_scale, out):
    """:func:`observation` of every copy: y (N, 6), the reference (N, 3, 3), the last input (N, 3), ``out``
    (N, 18) float32."""
    for i in range(y.shape[0]):
        observation(y, i, 0, reference, last_input, input_low, input_high, obs_scale, fine_scale, out)


@njit
def step(x, command, t0, t1, gust, sines, steps, dryden_state, dryden_noise, dryden_sigma, fault, noise, reference,
         x_out, applied, saturated, code, dryden_out, truth, obs, limit, effects, airframes, observation_scales,
         envelope, period, substeps):
    """One control period of every copy, as :meth:`uavgym.envs.fixed_wing_attitude.FixedWingAttitudeBatch.period` describes it.

    Per copy: the command (N, 3) saturated at ``limit`` (3,) and held; :data:`rk4` from the states ``x``
    (N, 12) at the times ``t0`` (N,) into ``x_out``, with the Dryden gust of the filter states ``dryden_state``
    (N, 3, 2) held (:func:`dryden_gust`, sigma ``dryden_sigma`` (N, 3)); with turbulence the filters moved one
    period on by this period's noise ``dryden_noise`` (N, 3, 2) into ``dryden_out``; then at the times ``t1``
    (N,), with the new Dryden gust and the reference ``reference`` (N, 3, 3), :func:`observe` into ``truth``
    (N, :data:`TRUTH_SIZE`), the termination code (0 running, 1 non-finite, 2 |alpha| or |beta| beyond
    ``envelope[0]``, 3 airspeed below ``envelope[1]``, 4 a body rate beyond ``envelope[2]``, 5 |mu| beyond
    ``envelope[3]``) and :func:`observation` of the measurement into ``obs``. The per-copy arrays (leading N)
    come first, then the constants:

    - ``effects`` = (T, step_time, has_step, fault_rate, fault_start, output_limit, (Phi, chol(Q_d), C),
      has_turbulence): the 1-cosine gust's duration (s), the steps' instants (3,) (s), the erf fault's rates
      (3,) (1/s) and onset (s), the output limits u_bar_1 (3,) (rad) and the Dryden filters
      (:meth:`uavgym.effects.turbulence.DrydenTurbulence.discrete`); an effect the scenario lacks is there as
      one that does nothing (zero amplitudes, filters and sigmas, steps at t = inf, limits inf), and the steps and
      the filters, which would cost time at every RK4 stage or period, are skipped without ``has_step`` and
      ``has_turbulence``;
    - ``airframes`` = (P, K, Ji, P0, C0, (V_0, rho_0, T_0)): the simulated airframe's aerodynamic, throttle and
      inverse-inertia constants, the controllers' model's aerodynamic and inertia constants and trim;
    - ``observation_scales`` = (input_low, input_high, obs_scale, fine_scale) of :func:`observation`.
    """
    work, w, wind = np.empty((5, STATE_SIZE)), np.empty((2, FORCING_SIZE)), np.zeros(3)
    duration, step_time, has_step, _, _, _, (Phi, chol, C), has_turbulence = effects
    P, K, Ji, _, _, _ = airframes
    input_low, input_high, obs_scale, fine_scale = observation_scales
    forcing_args, rhs_args = (wind, gust, duration, sines, steps, step_time, has_step), (applied, P, K, Ji)
    for i in range(x.shape[0]):
        for k in range(3):
            applied[i, k] = clip(command[i, k], limit[k])
            saturated[i, k] = abs(command[i, k]) >= limit[k]
        if has_turbulence:  # else the gust stays 0
            dryden_gust(i, dryden_state, dryden_sigma, C, wind)
        for c in range(STATE_SIZE):
            x_out[i, c] = x[i, c]
        rk4(x_out[i], i, t0[i], period, substeps, work, w, forcing_args, rhs_args)
        if has_turbulence:
            dryden_period(i, dryden_state, dryden_noise, Phi, chol, dryden_out)
            dryden_gust(i, dryden_out, dryden_sigma, C, wind)
        observe(x_out, i, t1[i], reference, forcing_args, rhs_args, fault, noise, effects, airframes, work[0], w[0],
                truth)
        finite = True
        for c in range(12):
            finite = finite and libm.isfinite(x_out[i, c])
        for k in range(3):
            finite = finite and libm.isfinite(truth[i, k])
        if not finite:
            code[i] = 1
        elif abs(truth[i, 0]) > envelope[0] or abs(truth[i, 1]) > envelope[0]:
            code[i] = 2
        elif truth[i, 3] < envelope[1]:
            code[i] = 3
        elif abs(x_out[i, 9]) > envelope[2] or abs(x_out[i, 10]) > envelope[2] or abs(x_out[i, 11]) > envelope[2]:
            code[i] = 4
        elif abs(truth[i, 2]) > envelope[3]:
            code[i] = 5
        else:
            code[i] = 0
        observation(truth, i, 22, reference, applied, input_low, input_high, obs_scale, fine_scale, obs)
