"""uavgym/SlungLoad-v0 (paper 004): the env (the contract every env meets is
tests/test_env_contract.py), the plant's physics (energy,
momentum, cable force, the Lagrange form, the pendulum period) and the observers' and controllers' defining
properties."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401
from baselines import controller_names, make_controller
from baselines.slung_load import CFO_GROUPS, CFOAntiSwing, ESOAntiSwing, WAAntiSwing, WDOAntiSwing, sig
from uavgym import kernels, metrics
from uavgym.control import Controller
from uavgym.effects.disturbances import SinusoidalDisturbance
from uavgym.integrators import integrate_zoh, rk4_step
from uavgym.plants import slung_load as plant
from uavgym.rollout import rollout
from uavgym.scenarios.slung_load import SCENARIOS

ENV_ID = "uavgym/SlungLoad-v0"
RESIDUAL_ID = "uavgym/SlungLoad-Residual-v0"
P = plant.SlungLoadParams()


def make(**kwargs):
    return gym.make(ENV_ID, **kwargs)


def f(x, u, w, p=P):
    return plant.derivatives(x, u, w, p.quad_mass, p.load_mass, p.cable_length, p.gravity)


# ---------------------------------------------------------------- conformance


def test_spaces_and_hover_action():
    env = make()
    assert env.unwrapped.scenario.name == "paper"
    assert env.action_space.shape == (3,) and env.observation_space.shape == (24,)
    spec = env.unwrapped.control_spec
    W = (P.quad_mass + P.load_mass) * P.gravity
    np.testing.assert_allclose(spec.input_high, [0.5 * W, 0.5 * W, 2 * W])
    np.testing.assert_allclose(spec.input_low, [-0.5 * W, -0.5 * W, 0.0])
    np.testing.assert_allclose(spec.denormalize(np.zeros(3)), [0, 0, W])  # a = 0 is the hover force
    # with no swing and no disturbance the hover force holds everything at rest
    still = dataclasses.replace(SCENARIOS["nominal"], initial_state=(0.0,) * 10)
    env = make(scenario=still)
    env.reset(seed=0)
    for _ in range(100):
        _, _, _, _, info = env.step(np.zeros(3, np.float32))
    np.testing.assert_allclose(info["state"], 0.0, atol=1e-12)
    assert info["cable_tension"] == pytest.approx(P.load_mass * P.gravity, rel=1e-12)


# ---------------------------------------------------------------- randomisation and bad values


def test_randomized_draws_the_payload_and_the_cable_but_tells_the_nominal_model():
    env = make(scenario="randomized")
    masses, lengths = set(), set()
    for seed in range(5):
        env.reset(seed=seed)
        masses.add(float(env.unwrapped.batch.load_mass[0]))
        lengths.add(float(env.unwrapped.batch.cable_length[0]))
    assert len(masses) == 5 and all(0.1 <= m <= 0.3 for m in masses)
    assert len(lengths) == 5 and all(0.7 <= v <= 1.3 for v in lengths)
    assert env.unwrapped.control_spec.model == P


def test_bad_values_raise():
    with pytest.raises(KeyError) as err:
        make(scenario="hover")
    for name in SCENARIOS:
        assert name in str(err.value)
    for field in ("quad_mass", "load_mass", "cable_length"):
        for bad in (0.0, -1.0, float("nan")):
            with pytest.raises(ValueError, match=field):
                plant.SlungLoadParams(**{field: bad})
    with pytest.raises(ValueError, match="thrust_to_weight"):
        plant.SlungLoadParams(thrust_to_weight=0.9)
    with pytest.raises(ValueError, match="Assumption 2"):
        dataclasses.replace(SCENARIOS["paper"], initial_state=(0, 0, 0, 1.6, 0, 0, 0, 0, 0, 0))
    with pytest.raises(ValueError, match="load_mass_scale"):
        dataclasses.replace(SCENARIOS["paper"], load_mass_scale=(0.0, 1.0))
    with pytest.raises(ValueError, match="whole multiple"):
        make(scenario=dataclasses.replace(SCENARIOS["paper"], physics_step=0.003))
    with pytest.raises(TypeError, match="SlungLoadParams"):
        CFOAntiSwing(gym.make("uavgym/QuadrotorAttitude-v0").unwrapped.control_spec)
    spec = make().unwrapped.control_spec
    with pytest.raises(ValueError, match="G4"):
        CFOAntiSwing(spec, group="G4")
    with pytest.raises(ValueError, match="r must"):
        CFOAntiSwing(spec, r=1.5)


def test_payload_leaving_the_lower_hemisphere_terminates_with_a_reason():
    flip = dataclasses.replace(SCENARIOS["nominal"], initial_state=(0, 0, 0, 1.4, 0, 0, 0, 0, 6.0, 0))
    env = make(scenario=flip)
    env.reset(seed=0)
    for k in range(50):
        obs, reward, terminated, truncated, info = env.step(np.zeros(3, np.float32))
        if terminated:
            break
    assert terminated and not truncated and k < 10
    assert "lower hemisphere" in info["termination"]
    assert reward == -1.0 and np.isfinite(obs).all()


# ---------------------------------------------------------------- plant physics


def _random_states(n, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (n, 10))
    x[:, 3:5] = rng.uniform(-1.2, 1.2, (n, 2))
    x[:, 8:10] = rng.uniform(-3, 3, (n, 2))
    return x, rng.uniform(-5, 5, (n, 3)) + [0, 0, 12.0], rng.uniform(-1, 1, (n, 3))


def test_closed_form_is_the_lagrange_form_7():
    x, u, w = _random_states(50)
    xd = f(x, u, w)
    R, Cn, G = plant.lagrange_form(x, P)
    lhs = np.einsum("nij,nj->ni", R, xd[:, 5:]) + Cn + G
    np.testing.assert_allclose(lhs, np.concatenate([u + w, np.zeros((50, 2))], axis=1), atol=1e-11)
    np.testing.assert_array_equal(R, np.transpose(R, (0, 2, 1)))
    assert np.linalg.eigvalsh(R).min() > 0  # Property 1


def test_energy_is_conserved_with_no_input_and_no_disturbance():
    x0 = np.array([[0.0, 0.0, 0.0, 0.3, -0.4, 0.3, -0.2, 0.1, 0.5, 0.4]])  # stays in the lower hemisphere
    zero = np.zeros((1, 3))
    e0 = plant.mechanical_energy(x0, P)[0]
    # the env's own integrator (one RK4 step per 10 ms period), U1 = 0: action (0, 0, -1)
    sc = dataclasses.replace(SCENARIOS["nominal"], initial_state=tuple(x0[0]), duration=1.5)
    env = make(scenario=sc)
    env.reset(seed=0)
    energies = []
    for _ in range(150):
        _, _, terminated, _, info = env.step(np.array([0, 0, -1], np.float32))
        assert not terminated and np.all(info["applied_input"] == 0.0)
        energies.append(plant.mechanical_energy(info["state"][None], P)[0])
    drift = np.max(np.abs(np.array(energies) - e0))
    assert drift < 1e-9  # measured 7e-12 J over 1.5 s while it falls 11 m (130 J turned into kinetic energy)
    assert info["state"][2] < -10.0  # it is falling freely
    # and the drift shrinks like h^4 with the step: the integrator's error, not the model's
    x = x0.copy()
    for _ in range(1500):
        x = rk4_step(lambda s, t: f(s, zero, zero), x, 1e-3)
    assert abs(plant.mechanical_energy(x, P)[0] - e0) < 1e-12


def _load_acceleration(x, u, w, h=1e-5):
    """p_L'' by central differences of V_L along the exact flow."""
    g = lambda s, t: f(s, u, w)  # noqa: E731
    ahead, back = rk4_step(g, x, h), rk4_step(g, x, -h)
    return (plant.load_velocity(ahead, P.cable_length) - plant.load_velocity(back, P.cable_length)) / (2 * h)


def test_total_momentum_law_and_cable_force_along_the_cable():
    x, u, w = _random_states(20, seed=1)
    xd = f(x, u, w)
    aq, al = xd[:, 5:8], _load_acceleration(x, u, w)
    e3 = np.array([0, 0, 1.0])
    M, m, g = P.quad_mass, P.load_mass, P.gravity
    # m_Q a_Q + m_L a_L = U1 + d - (m_Q + m_L) g e3
    np.testing.assert_allclose(M * aq + m * al, u + w - (M + m) * g * e3, atol=1e-6)
    # the cable's force on the load, m_L a_L + m_L g e3, is -h q: along the cable, with the model's tension
    force = m * al + m * g * e3
    q = plant.cable_direction(x[:, 3], x[:, 4])
    h = plant.cable_tension(x, u, w, M, m, P.cable_length)
    np.testing.assert_allclose(force, -h[:, None] * q, atol=1e-6)
    assert np.linalg.norm(np.cross(force, q), axis=1).max() < 1e-6 * np.linalg.norm(force, axis=1).max()
    assert np.abs(h).min() > 0.01  # non-trivial forces


def test_small_swing_period_under_the_hover_force():
    """Under U1 = (m_Q + m_L) g e3 the pivot recoils: T = 2 pi sqrt(m_Q l / ((m_Q + m_L) g))."""
    x = np.zeros((1, 10))
    x[0, 3] = 0.01
    u, zero = np.array([[0, 0, (P.quad_mass + P.load_mass) * P.gravity]]), np.zeros((1, 3))
    h, t, alpha = 1e-3, [0.0], [x[0, 3]]
    for k in range(6000):
        x = rk4_step(lambda s, tau: f(s, u, zero), x, h)
        t.append((k + 1) * h)
        alpha.append(x[0, 3])
    alpha, t = np.array(alpha), np.array(t)
    down = np.nonzero((alpha[:-1] > 0) & (alpha[1:] <= 0))[0]
    crossings = t[down] + h * alpha[down] / (alpha[down] - alpha[down + 1])
    period = np.mean(np.diff(crossings))
    expected = 2 * np.pi * np.sqrt(P.quad_mass * P.cable_length / ((P.quad_mass + P.load_mass) * P.gravity))
    assert period == pytest.approx(expected, rel=1e-4)
    assert abs(period - 2 * np.pi * np.sqrt(P.cable_length / P.gravity)) > 0.05  # not the fixed-pivot period


@pytest.mark.skipif(not kernels.enabled(), reason="numba kernels are off (UAVGYM_NUMBA=0 or no numba)")
def test_integrate_kernel_matches_the_numpy_integrator():
    from uavgym.kernels import slung_load as kernel

    x, u, w = _random_states(300, seed=4)
    rng = np.random.default_rng(5)
    m, l = P.load_mass * rng.uniform(0.5, 1.5, 300), P.cable_length * rng.uniform(0.7, 1.3, 300)
    expected = integrate_zoh(lambda s, t: plant.derivatives(s, u, w, P.quad_mass, m, l, P.gravity), x, 0.01, 2)
    out = np.empty_like(x)
    kernel.integrate(x, u, w, m, l, out, P.quad_mass, P.gravity, 0.01, 2)
    np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-12)
    # and an episode of the env is the same on both paths
    runs = []
    for use_kernel in (True, False):
        env = make(scenario="randomized").unwrapped
        env.batch.use_kernel = use_kernel
        env.reset(seed=2)
        rng = np.random.default_rng(0)
        runs.append([env.step(rng.uniform(-0.5, 0.5, 3).astype(np.float32))[4]["state"] for _ in range(300)])
    np.testing.assert_allclose(runs[0], runs[1], rtol=0, atol=1e-10)


def test_peak_swing_angle_metric():
    assert metrics.peak_swing_angle(np.array([0.0, 0.3, -0.1]), np.zeros(3)) == pytest.approx(0.3)
    a, b = np.array([0.2]), np.array([-0.15])
    assert metrics.peak_swing_angle(a, b) == pytest.approx(np.arccos(np.cos(0.2) * np.cos(0.15)))
    with pytest.raises(ValueError):
        metrics.peak_swing_angle(np.zeros(0), np.zeros(0))


# ---------------------------------------------------------------- observers and controllers


def test_registry_names_the_six_controllers():
    assert controller_names(ENV_ID) == ["paper", "eso", "pid", "nf", "wa", "wdo"]
    spec = make().unwrapped.control_spec
    for name in controller_names(ENV_ID):
        assert isinstance(make_controller(ENV_ID, name, spec), Controller)


@pytest.mark.parametrize("group", sorted(CFO_GROUPS))
def test_cfo_error_system_is_hurwitz_with_the_shipped_gains(group):
    ctrl = CFOAntiSwing(make().unwrapped.control_spec, group=group)
    A = ctrl.observer.error_matrix()
    assert A.shape == (15, 15)
    eig = np.linalg.eigvals(A)
    assert eig.real.max() < 0
    g = CFO_GROUPS[group]
    # per channel: s^3 + n2 s^2 + (n1 + eta2 n2) s + eta1 n1, the characteristic polynomial of (16)-(19)
    roots = np.roots([1.0, g["n2"], g["n1"] + g["eta2"] * g["n2"], g["eta1"] * g["n1"]])
    assert np.abs(eig[:, None] - roots[None, :]).min(axis=1).max() < 1e-6  # every eigenvalue is a root ...
    assert np.abs(eig[None, :] - roots[:, None]).min(axis=1).max() < 1e-6  # ... and every root an eigenvalue


def _constant_disturbance_run(cls, **kwargs):
    d = (0.4, -0.3, 0.2)
    const = SinusoidalDisturbance(amplitude=d, frequency=(0.0,) * 3, phase=(np.pi / 2,) * 3)  # sin(pi/2) = 1
    sc = dataclasses.replace(SCENARIOS["paper"], disturbance=const, duration=10.0)
    env = make(scenario=sc)
    tr = rollout(env, cls(env.unwrapped.control_spec, 1, **kwargs), seed=0)
    return tr, np.array(d)


def test_cfo_estimate_converges_on_a_constant_disturbance_without_peaking():
    tr, d = _constant_disturbance_run(CFOAntiSwing)
    t, est = tr["estimate_time"], tr["estimate"]
    assert tr["termination"] is None
    assert np.abs(est[t >= 6.0] - d).max() < 1e-4  # measured 2.4e-5 N (1e-5 N after 8 s)
    assert np.abs(est[t >= 1.0] - d).max() < 0.02  # measured 6e-3 N while the vehicle still moves
    assert np.abs(est).max() < 1.2 * np.abs(d).max()  # no initial peaking (measured 0.43 N for |d|max 0.4 N)
    # the disturbance is compensated: the position settles on the set point
    assert np.abs(tr["tracking_error"][-1]).max() < 1e-3  # measured 1.7e-4 m
    # the linear ESO started from zero (the classical peaking setting) overshoots by an order of magnitude
    tr, _ = _constant_disturbance_run(ESOAntiSwing, observer_start="zero")
    assert np.abs(tr["estimate"]).max() > 5 * np.abs(d).max()  # measured 4.4 N
    assert np.abs(tr["estimate"][tr["estimate_time"] >= 6.0] - d).max() < 1e-3  # it converges too (1.7e-4 N)
    tr, _ = _constant_disturbance_run(CFOAntiSwing, observer_start="zero")
    assert np.abs(tr["estimate"]).max() < 1.2 * np.abs(d).max()  # the CFO does not peak (0.42 N)


def test_signed_power():
    x = np.array([-4.0, -1e-9, 0.0, 0.25, 9.0])
    nz = x[x != 0]
    np.testing.assert_allclose(sig(nz, 0.5, eps=0.0), np.sign(nz) * np.sqrt(np.abs(nz)))
    np.testing.assert_allclose(sig(x, 0.5), x / np.sqrt(np.abs(x) + 1e-4))
    assert sig(x, 1.0) is x
    assert np.all(np.isfinite(sig(x, 0.5)))  # regularised at 0


def test_anti_swing_term_takes_the_energy_out_of_the_swing():
    env = make(scenario="nominal")
    spec = env.unwrapped.control_spec
    paper, wa = rollout(env, CFOAntiSwing(spec), seed=0), rollout(env, WAAntiSwing(spec), seed=0)
    mp, mw = env.unwrapped.episode_metrics(paper), env.unwrapped.episode_metrics(wa)
    assert mp["swing_settling_s"] < 0.5 * mw["swing_settling_s"]  # measured 3.7 vs 18.2 s
    assert mp["position_settling_s"] < 6.0 and mp["steady_rms_m"] < 1e-3
    e = paper["swing_energy"]
    assert e[-1] < 1e-6 * e[0] and wa["swing_energy"][-1] > 1e-4 * e[0]


def test_without_compensation_the_disturbance_pulls_the_quadrotor_off():
    env = make()
    spec = env.unwrapped.control_spec
    mp = env.unwrapped.episode_metrics(rollout(env, CFOAntiSwing(spec), seed=0))
    mw = env.unwrapped.episode_metrics(rollout(env, WDOAntiSwing(spec), seed=0))
    assert mp["steady_rms_m"] < 0.005 and mw["steady_rms_m"] > 0.1  # measured 0.0011 vs 0.27 m

