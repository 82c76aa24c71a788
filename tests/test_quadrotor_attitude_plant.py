"""Dynamics of the quadrotor attitude plant and the fixed-step integrators."""

import numpy as np
import pytest

from uavgym.integrators import integrate_zoh, rk4_step, substeps_for
from uavgym.plants import quadrotor_attitude as plant
from uavgym.scenarios.quadrotor_attitude import SCENARIOS

J = plant.AttitudeParams().J
DT = SCENARIOS["paper"].control_period  # 10 ms: the env's control period
H = SCENARIOS["paper"].physics_step  # 5 ms: the env's RK4 step
SUBSTEPS = substeps_for(DT, H)


def _simulate(x0, u, w, J, duration, record=None):
    """Integrate the plant like the env does (ZOH over DT, RK4 substeps of H); return the final state."""
    x = np.atleast_2d(np.asarray(x0, dtype=float))
    u, w = np.atleast_2d(u), np.atleast_2d(w)

    def f(x, tau):
        return plant.derivatives(x, u, w, J)

    for _ in range(int(round(duration / DT))):
        x = integrate_zoh(f, x, DT, SUBSTEPS)
        if record is not None:
            record(x)
    return x


def _rotation(attitude):
    """Body-to-inertial rotation R = Rz(psi) Ry(theta) Rx(phi) of Z-Y-X Euler angles."""
    phi, theta, psi = attitude
    cx, sx, cy, sy, cz, sz = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


# ---------------------------------------------------------------- torque-free motion


OMEGA0 = np.array([1.0, -0.7, 0.5])


def test_torque_free_conserves_energy_and_momentum_magnitude():
    # RK4 at 5 ms keeps both invariants to ~1e-14 over 5 s; forward Euler at the same step drifts by ~3e-3.
    x0 = np.concatenate([np.zeros(3), OMEGA0])
    energy0 = 0.5 * np.sum(J * OMEGA0**2)
    momentum0 = np.linalg.norm(J * OMEGA0)
    drift = {"energy": 0.0, "momentum": 0.0}

    def record(x):
        om = x[0, 3:]
        drift["energy"] = max(drift["energy"], abs(0.5 * np.sum(J * om**2) - energy0) / energy0)
        drift["momentum"] = max(drift["momentum"], abs(np.linalg.norm(J * om) - momentum0) / momentum0)

    x = _simulate(x0, np.zeros(3), np.zeros(3), J, 5.0, record)
    assert drift["energy"] < 1e-9
    assert drift["momentum"] < 1e-9
    # the motion is not trivial: the rates really changed (the body tumbles about an intermediate axis)
    assert np.linalg.norm(x[0, 3:] - OMEGA0) > 0.3


def test_torque_free_conserves_inertial_angular_momentum_vector():
    # R(Theta) J omega is constant in the inertial frame. Unlike the two magnitudes above, this vector
    # also catches a wrong sign of the gyroscopic term (it drifts by ~90 %) and a wrong W(Theta).
    x0 = np.concatenate([np.zeros(3), OMEGA0])
    L0 = _rotation(x0[:3]) @ (J * OMEGA0)
    worst = {"err": 0.0, "tilt": 0.0}

    def record(x):
        L = _rotation(x[0, :3]) @ (J * x[0, 3:])
        worst["err"] = max(worst["err"], np.linalg.norm(L - L0) / np.linalg.norm(L0))
        worst["tilt"] = max(worst["tilt"], abs(x[0, 1]))

    _simulate(x0, np.zeros(3), np.zeros(3), J, 1.5, record)
    assert worst["tilt"] > 0.5  # a real 3-axis attitude change, still away from theta = pi/2
    assert worst["err"] < 1e-9


def test_derivatives_match_euler_equations():
    # J1 p' = (J2 - J3) q r, J2 q' = (J3 - J1) r p, J3 r' = (J1 - J2) p q, plus (u + w) / J
    p, q, r = OMEGA0
    u = np.array([0.1, -0.2, 0.05])
    w = np.array([-0.03, 0.04, 0.02])
    x = np.concatenate([np.zeros(3), OMEGA0])[None]
    xdot = plant.derivatives(x, u[None], w[None], J)
    expected_rate = np.array(
        [(J[1] - J[2]) * q * r, (J[2] - J[0]) * r * p, (J[0] - J[1]) * p * q]
    ) / J + (u + w) / J
    np.testing.assert_allclose(xdot[0, 3:], expected_rate, rtol=1e-12, atol=1e-14)
    # at zero attitude W = I, so the Euler-angle rates are the body rates
    np.testing.assert_allclose(xdot[0, :3], OMEGA0, rtol=0, atol=1e-15)


# ---------------------------------------------------------------- constant torque from rest


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_constant_torque_from_rest_is_uniform_acceleration(axis):
    tau = 0.05
    duration = 1.0
    u = np.zeros(3)
    w = np.zeros(3)
    u[axis] = 0.6 * tau  # input and disturbance add up
    w[axis] = 0.4 * tau
    x = _simulate(np.zeros(6), u, w, J, duration)[0]
    alpha = tau / J[axis]
    expected = np.zeros(6)
    expected[axis] = 0.5 * alpha * duration**2
    expected[3 + axis] = alpha * duration
    assert expected[axis] > 0.5  # a large angle: the check is not trivially small
    np.testing.assert_allclose(x, expected, rtol=0, atol=1e-10)


def test_per_copy_inertia_matches_shared_inertia():
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-0.5, 0.5, (5, 3)), rng.uniform(-2, 2, (5, 3))], axis=1)
    u = rng.uniform(-0.5, 0.5, (5, 3))
    w = rng.uniform(-0.5, 0.5, (5, 3))
    np.testing.assert_array_equal(plant.derivatives(x, u, w, J), plant.derivatives(x, u, w, np.tile(J, (5, 1))))
    # and a per-copy J really is used per copy
    J2 = np.tile(J, (5, 1))
    J2[2] *= 2.0
    d = plant.derivatives(x, u, w, J2)
    d_ref = plant.derivatives(x[2:3], u[2:3], w[2:3], 2.0 * J)
    np.testing.assert_allclose(d[2], d_ref[0], rtol=1e-14)


# ---------------------------------------------------------------- W(Theta)


def test_euler_rate_matrix_is_identity_at_zero_attitude():
    np.testing.assert_array_equal(plant.euler_rate_matrix(np.zeros((1, 3)))[0], np.eye(3))


def test_euler_rate_matrix_hand_computed_case():
    # phi = pi/6, theta = pi/4: s_phi = 1/2, c_phi = sqrt(3)/2, t_theta = 1, c_theta = sqrt(2)/2; psi is irrelevant
    s3, s2 = np.sqrt(3.0), np.sqrt(2.0)
    expected = np.array(
        [
            [1.0, 0.5, s3 / 2],
            [0.0, s3 / 2, -0.5],
            [0.0, 0.5 / (s2 / 2), (s3 / 2) / (s2 / 2)],
        ]
    )
    for psi in (0.0, 1.3, -2.0):
        W = plant.euler_rate_matrix(np.array([[np.pi / 6, np.pi / 4, psi]]))[0]
        np.testing.assert_allclose(W, expected, rtol=0, atol=1e-14)


def test_euler_rate_matrix_inverts_the_body_rate_map():
    # omega = E(Theta) Theta_dot with E = [[1, 0, -s_theta], [0, c_phi, s_phi c_theta], [0, -s_phi, c_phi c_theta]]
    rng = np.random.default_rng(0)
    att = rng.uniform(-1.2, 1.2, (20, 3))
    W = plant.euler_rate_matrix(att)
    sp, cp = np.sin(att[:, 0]), np.cos(att[:, 0])
    st, ct = np.sin(att[:, 1]), np.cos(att[:, 1])
    E = np.zeros((20, 3, 3))
    E[:, 0, 0] = 1.0
    E[:, 0, 2] = -st
    E[:, 1, 1] = cp
    E[:, 1, 2] = sp * ct
    E[:, 2, 1] = -sp
    E[:, 2, 2] = cp * ct
    np.testing.assert_allclose(W @ E, np.broadcast_to(np.eye(3), (20, 3, 3)), atol=1e-12)


def test_batch_rows_do_not_depend_on_batch_size():
    rng = np.random.default_rng(1)
    att = rng.uniform(-1.0, 1.0, (5, 3))
    x = np.concatenate([att, rng.uniform(-2, 2, (5, 3))], axis=1)
    u = rng.uniform(-0.8, 0.8, (5, 3))
    w = rng.uniform(-0.5, 0.5, (5, 3))
    W5 = plant.euler_rate_matrix(att)
    d5 = plant.derivatives(x, u, w, J)
    g5 = plant.gyroscopic_torque(x[:, 3:], J)
    assert W5.shape == (5, 3, 3) and d5.shape == (5, 6) and g5.shape == (5, 3)
    for i in range(5):
        W1 = plant.euler_rate_matrix(att[i : i + 1])
        assert W1.shape == (1, 3, 3)
        np.testing.assert_array_equal(W1[0], W5[i])
        d1 = plant.derivatives(x[i : i + 1], u[i : i + 1], w[i : i + 1], J)
        assert d1.shape == (1, 6)
        np.testing.assert_array_equal(d1[0], d5[i])
        np.testing.assert_array_equal(plant.gyroscopic_torque(x[i : i + 1, 3:], J)[0], g5[i])


# ---------------------------------------------------------------- parameters


def test_params_defaults_are_the_papers_inertia():
    p = plant.AttitudeParams()
    np.testing.assert_array_equal(p.J, [0.021029, 0.021633, 0.039424])
    assert p.torque_limit == 0.8


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(inertia=(0.0, 0.02, 0.04)),
        dict(inertia=(0.02, -0.02, 0.04)),
        dict(inertia=(0.02, 0.02, float("nan"))),
        dict(inertia=(0.02, 0.02)),
        dict(torque_limit=0.0),
        dict(torque_limit=-0.8),
        dict(torque_limit=float("inf")),
    ],
)
def test_params_reject_non_physical_values(kwargs):
    with pytest.raises(ValueError):
        plant.AttitudeParams(**kwargs)


# ---------------------------------------------------------------- integrators


def _decay_error(substeps, T=1.0):
    x = integrate_zoh(lambda x, tau: -x, np.ones((1, 1)), T, substeps)
    return abs(x[0, 0] - np.exp(-T))


def test_rk4_is_fourth_order():
    e1, e2, e4 = _decay_error(10), _decay_error(20), _decay_error(40)
    assert 14.0 < e1 / e2 < 18.0
    assert 14.0 < e2 / e4 < 18.0
    assert e1 < 1e-6  # and the constant is small (h = 0.1 on x' = -x)


def test_rk4_single_step_matches_taylor_series():
    # one RK4 step on x' = x reproduces exp(h) to the h^4 term exactly
    h = 0.1
    x = rk4_step(lambda x, tau: x, np.ones((1, 1)), h)
    assert x[0, 0] == pytest.approx(1 + h + h**2 / 2 + h**3 / 6 + h**4 / 24, rel=1e-15)


def test_integrate_zoh_passes_the_time_offset():
    # x' = cos(tau) from 0 over 1 s: x = sin(1). A solver ignoring tau would give 1.0.
    x = integrate_zoh(lambda x, tau: np.full_like(x, np.cos(tau)), np.zeros((1, 1)), 1.0, 20)
    assert x[0, 0] == pytest.approx(np.sin(1.0), abs=1e-8)
    # and rk4_step itself evaluates at tau, tau + h/2, tau + h
    y = rk4_step(lambda x, tau: np.full_like(x, np.cos(tau)), np.zeros((1, 1)), 0.05, tau=0.5)
    assert y[0, 0] == pytest.approx(np.sin(0.55) - np.sin(0.5), abs=1e-10)


def test_integrate_zoh_rejects_non_positive_substeps():
    f = lambda x, tau: -x  # noqa: E731
    for n in (0, -1):
        with pytest.raises(ValueError, match="substeps"):
            integrate_zoh(f, np.ones((1, 1)), 0.01, n)


@pytest.mark.parametrize(
    "period, step, n", [(0.01, 0.005, 2), (0.01, 0.01, 1), (0.01, 0.001, 10), (0.02, 0.005, 4), (0.1, 0.01, 10)]
)
def test_substeps_for_whole_multiples(period, step, n):
    assert substeps_for(period, step) == n


@pytest.mark.parametrize("period, step", [(0.01, 0.003), (0.01, 0.004), (0.01, 0.02), (0.01, 0.0075)])
def test_substeps_for_rejects_non_multiples(period, step):
    with pytest.raises(ValueError, match="multiple"):
        substeps_for(period, step)


@pytest.mark.parametrize(
    "period, step",
    [(0.0, 0.005), (-0.01, 0.005), (float("nan"), 0.005), (float("inf"), 0.005),
     (0.01, 0.0), (0.01, -0.005), (0.01, float("nan")), (0.01, float("inf"))],
)
def test_substeps_for_rejects_non_positive_values(period, step):
    with pytest.raises(ValueError):
        substeps_for(period, step)
