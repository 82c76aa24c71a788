"""The 6-DOF quadrotor of paper 003: plant, rotor mapping, decoupling, env API, controllers and metrics."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401  (registers the env ids)
from baselines import controller_names, make_controller
from baselines.quadrotor_trajectory.dual_loop import allocate_thrusts, attitude_from_virtual, virtual_from_attitude
from baselines.quadrotor_trajectory.npbssm import NPBSSM, NPBSSMGains, ObserverGains
from uavgym import metrics
from uavgym.control import Controller
from uavgym.angles import wrap_angle
from uavgym.envs.quadrotor_trajectory import QuadrotorTrajectoryEnv, QuadrotorTrajectoryBatch
from uavgym.plants import quadrotor_trajectory as plant
from uavgym.rewards import TrackingReward
from uavgym.rollout import rollout
from uavgym.scenarios.quadrotor_trajectory import PAPER_DISTURBANCE, SCENARIOS

ENV_ID = "uavgym/QuadrotorTrajectory-v0"
RESIDUAL_ID = "uavgym/QuadrotorTrajectory-Residual-v0"
P = plant.QuadrotorParams()
_CACHE = {}


def run(scenario, name):
    """One seeded episode (cached; ~3 s each)."""
    if (scenario, name) not in _CACHE:
        env = gym.make(ENV_ID, scenario=scenario)
        _CACHE[scenario, name] = rollout(env, make_controller(ENV_ID, name, env.unwrapped.control_spec), seed=0)
    return _CACHE[scenario, name]


# ---------------------------------------------------------------- plant


def test_rotor_mapping_round_trips_and_matches_the_paper():
    rng = np.random.default_rng(0)
    F = rng.uniform(0, 10, (50, 4))
    U = plant.thrusts_to_inputs(F, 0.2, 0.0245)
    np.testing.assert_allclose(plant.inputs_to_thrusts(U, 0.2, 0.0245), F, atol=1e-12)
    F1, F2, F3, F4 = F.T
    np.testing.assert_allclose(U[:, 0], F1 + F2 + F3 + F4, atol=1e-12)
    np.testing.assert_allclose(U[:, 1], (F4 - F2) * 0.2, atol=1e-12)
    np.testing.assert_allclose(U[:, 2], (F3 - F1) * 0.2, atol=1e-12)
    np.testing.assert_allclose(U[:, 3], (F1 + F3 - F2 - F4) * 0.0245, atol=1e-12)
    U2 = rng.normal(size=(20, 4))
    np.testing.assert_allclose(plant.thrusts_to_inputs(plant.inputs_to_thrusts(U2, 0.3, 0.01), 0.3, 0.01), U2, atol=1e-12)


def test_hover_thrust_balances_gravity():
    assert P.hover_thrust == pytest.approx(2.0 * 9.8 / 4)
    x = np.zeros((1, 12))
    x[0, 5] = 0.7  # yaw does not matter at level attitude
    U = plant.thrusts_to_inputs(np.full((1, 4), P.hover_thrust), P.arm_length, P.drag_coefficient)
    xdot = plant.derivatives(x, U, np.zeros((1, 6)), P.mass, P.J, P.gravity)
    np.testing.assert_allclose(xdot, 0.0, atol=1e-12)
    # 10 % more thrust accelerates up by 0.98 m/s^2
    U = plant.thrusts_to_inputs(np.full((1, 4), 1.1 * P.hover_thrust), P.arm_length, P.drag_coefficient)
    assert plant.derivatives(x, U, np.zeros((1, 6)), P.mass, P.J, P.gravity)[0, 8] == pytest.approx(0.98)


def test_derivatives_match_the_paper_equations():
    rng = np.random.default_rng(1)
    x = rng.normal(scale=0.4, size=(8, 12))
    U = rng.uniform(0.1, 2.0, (8, 4)) * np.array([20, 0.1, 0.1, 0.05])
    w = rng.normal(size=(8, 6))
    J = rng.uniform(0.001, 0.005, (8, 3))
    m = rng.uniform(1.5, 2.5, 8)
    xd = plant.derivatives(x, U, w, m, J, 9.8)
    phi, th, psi = x[:, 3], x[:, 4], x[:, 5]
    dphi, dth, dpsi = x[:, 9], x[:, 10], x[:, 11]
    Ix, Iy, Iz = J.T
    np.testing.assert_allclose(xd[:, :6], x[:, 6:])
    np.testing.assert_allclose(xd[:, 6], U[:, 0] / m * (np.cos(phi) * np.sin(th) * np.cos(psi) + np.sin(phi) * np.sin(psi)) + w[:, 0])
    np.testing.assert_allclose(xd[:, 7], U[:, 0] / m * (np.cos(phi) * np.sin(th) * np.sin(psi) - np.sin(phi) * np.cos(psi)) + w[:, 1])
    np.testing.assert_allclose(xd[:, 8], U[:, 0] / m * np.cos(phi) * np.cos(th) - 9.8 + w[:, 2])
    np.testing.assert_allclose(xd[:, 9], U[:, 1] / Ix + (Iy - Iz) / Ix * dth * dpsi + w[:, 3])
    np.testing.assert_allclose(xd[:, 10], U[:, 2] / Iy + (Iz - Ix) / Iy * dphi * dpsi + w[:, 4])
    np.testing.assert_allclose(xd[:, 11], U[:, 3] / Iz + (Ix - Iy) / Iz * dphi * dth + w[:, 5])


@pytest.mark.parametrize("kwargs", [dict(mass=0.0), dict(mass=-2.0), dict(inertia=(0.002, 0.0, 0.002)),
                                    dict(arm_length=0.0), dict(thrust_max=-1.0), dict(thrust_min=11.0),
                                    dict(drag_coefficient=float("nan")), dict(inertia=(1.0, 2.0))])
def test_bad_params_raise(kwargs):
    with pytest.raises(ValueError):
        plant.QuadrotorParams(**kwargs)


def test_paper_disturbance_formula():
    t = np.linspace(0, 10, 101)
    d = PAPER_DISTURBANCE.evaluate(t, np.tile(np.array([[1.0], [1.0], [0.0]]), (101, 1, 6)))
    D = 0.5 * np.sin(t) + 0.5 * np.sin(t) ** 3 + 0.5 * np.cos(t) ** 3 + 0.001 * np.exp(-t)
    np.testing.assert_allclose(d, np.repeat(D[:, None], 6, axis=1), atol=1e-12)


# ---------------------------------------------------------------- decoupling and mixer


def test_decoupling_gives_back_the_virtual_inputs():
    rng = np.random.default_rng(2)
    n = 200
    u = np.stack([rng.uniform(-8, 8, n), rng.uniform(-8, 8, n), rng.uniform(5, 40, n)], axis=1)
    psi_d = rng.uniform(-np.pi, np.pi, n)
    phi_d, theta_d, U1 = attitude_from_virtual(u, psi_d)
    assert np.all(U1 > 0) and np.all(np.abs(phi_d) < np.pi / 2) and np.all(np.abs(theta_d) < np.pi / 2)
    back = virtual_from_attitude(U1, np.stack([phi_d, theta_d, psi_d], axis=1))
    np.testing.assert_allclose(back, u, rtol=1e-10, atol=1e-10)
    # and the desired attitude is what the paper's formulas give for one hand-picked case
    phi_d, theta_d, U1 = attitude_from_virtual(np.array([[2.0, 0.0, 19.6]]), np.array([0.0]))
    assert theta_d[0] == pytest.approx(np.arctan(2.0 / 19.6)) and phi_d[0] == pytest.approx(0.0, abs=1e-15)
    assert U1[0] == pytest.approx(np.hypot(2.0, 19.6))


def test_allocation_keeps_torques_when_thrust_is_too_large():
    U = np.array([[100.0, 0.3, -0.2, 0.05], [20.0, 0.1, 0.0, 0.0]])
    F = allocate_thrusts(U, P)
    assert np.all(F <= P.thrust_max + 1e-12) and np.all(F >= P.thrust_min - 1e-12)
    U_back = plant.thrusts_to_inputs(F, P.arm_length, P.drag_coefficient)
    np.testing.assert_allclose(U_back[:, 1:], U[:, 1:], atol=1e-12)  # the torques survive
    assert U_back[0, 0] < 40.0 and U_back[1, 0] == pytest.approx(20.0)  # feasible thrust untouched


# ---------------------------------------------------------------- metrics


def test_rmse_and_sdte_match_hand_computation():
    e = np.array([[3.0, 4.0, 0.0, 0.1], [0.0, 0.0, 0.0, -0.1], [1.0, 2.0, 2.0, 0.0], [0.0, 0.0, 1.0, 0.2]])
    np.testing.assert_allclose(metrics.rmse_per_axis(e), np.sqrt([10 / 4, 20 / 4, 5 / 4, 0.06 / 4]))
    T = np.array([5.0, 0.0, 3.0, 1.0])  # norms of the position errors
    expected = np.sqrt(np.mean((T - 2.25) ** 2))  # population std, 1/n
    assert metrics.sdte(e[:, :3]) == pytest.approx(expected)
    assert metrics.sdte(e[:, :3]) == pytest.approx(np.std(T))
    assert metrics.sdte(np.tile([[1.0, 2.0, 2.0]], (5, 1))) == 0.0  # constant error: no spread
    with pytest.raises(ValueError):
        metrics.sdte(e)  # four channels
    with pytest.raises(ValueError):
        metrics.sdte(np.zeros((0, 3)))


# ---------------------------------------------------------------- env conformance


def test_spaces_registration_and_experts():
    env = gym.make(ENV_ID)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
    assert env.observation_space.shape == (26,)
    assert gym.make(RESIDUAL_ID).observation_space.shape == (30,)
    assert controller_names(ENV_ID) == ["paper", "itbssm", "abs", "evbssm", "clbs"]
    assert isinstance(gym.make(RESIDUAL_ID).unwrapped.plain, QuadrotorTrajectoryEnv)  # the plain env inside
    spec = env.unwrapped.control_spec
    for name in controller_names(ENV_ID):
        assert isinstance(make_controller(ENV_ID, name, spec), Controller)
    assert isinstance(make_controller(ENV_ID, "paper", spec), NPBSSM)


def test_paper_initial_state_and_info():
    obs, info = gym.make(ENV_ID, scenario="paper").reset(seed=3)
    np.testing.assert_array_equal(info["position"], [0.5, 1.4, -0.4])
    np.testing.assert_allclose(info["attitude"], [0.0, 0.0, np.pi / 10])
    np.testing.assert_allclose(info["reference"], [0.0, 1.0, 5.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(info["tracking_error"], [0.5, 0.4, -5.4, np.pi / 10])
    np.testing.assert_allclose(obs[0:3], [0.5, 0.4, -5.4], rtol=1e-6)


def test_hover_action_with_no_disturbance_matches_free_motion():
    # a level start on the reference's z at rest: hover thrust keeps z, x, y constant
    sc = dataclasses.replace(SCENARIOS["paper-nominal"], name="level", initial_attitude=(0.0, 0.0, 0.0))
    env = gym.make(ENV_ID, scenario=sc)
    env.reset(seed=0)
    a = env.unwrapped.control_spec.normalize(np.full(4, P.hover_thrust)).astype(np.float32)
    for k in range(100):
        _, reward, terminated, truncated, info = env.step(a)
    assert not terminated
    np.testing.assert_allclose(info["position"], [0.5, 1.4, -0.4], atol=1e-5)
    np.testing.assert_allclose(info["applied_input"], np.float32(a[0]) * 5 + 5, atol=1e-6)
    assert info["time"] == pytest.approx(0.5)
    np.testing.assert_allclose(info["body_input"][0], 4 * info["applied_input"][0], rtol=1e-12)


def test_step_info_disturbance_and_saturation():
    env = gym.make(ENV_ID, scenario="paper")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1.0, -1.0, 0.0, 0.5], np.float32))
    t = info["time"]
    D = 0.5 * np.sin(t) + 0.5 * np.sin(t) ** 3 + 0.5 * np.cos(t) ** 3 + 0.001 * np.exp(-t)
    np.testing.assert_allclose(info["disturbance"], np.full(6, D), atol=1e-12)
    np.testing.assert_allclose(info["applied_input"], [10.0, 0.0, 5.0, 7.5], atol=1e-6)
    np.testing.assert_array_equal(info["saturated"], [True, True, False, False])


def test_randomized_draws_differ_by_seed_and_stay_in_range():
    sc = SCENARIOS["randomized"]
    pos = []
    for seed in (0, 1, 2):
        env = gym.make(ENV_ID, scenario="randomized")
        _, info = env.reset(seed=seed)
        b = env.unwrapped.batch
        assert np.all(np.abs(info["position"] - np.asarray(sc.initial_position)) <= 1.0)
        assert 0.8 * P.mass <= b.mass[0] <= 1.2 * P.mass
        assert np.all((b.J[0] >= 0.8 * P.J) & (b.J[0] <= 1.2 * P.J))
        pos.append(info["position"])
    assert not np.allclose(pos[0], pos[1]) and not np.allclose(pos[1], pos[2])


def test_batch_copies_match_the_single_env():
    # copy i of a batch seeded like a single env draws the same episode
    sc = SCENARIOS["randomized"]
    batch = QuadrotorTrajectoryBatch(sc, 3, TrackingReward())
    rngs = [np.random.default_rng(s) for s in (10, 11, 12)]
    batch.reset(rngs, [0, 1, 2])
    single = QuadrotorTrajectoryBatch(sc, 1, TrackingReward())
    single.reset([np.random.default_rng(11)], [0])
    np.testing.assert_array_equal(batch.x[1], single.x[0])
    command = np.full((3, 4), 6.0)
    _, _, _, info = batch.step(command)
    _, _, _, info1 = single.step(command[:1])
    np.testing.assert_array_equal(info["position"][1], info1["position"][0])
    np.testing.assert_array_equal(batch.observation(batch.measurement())[1], single.observation(single.measurement())[0])


# ---------------------------------------------------------------- bad inputs and episode end


def test_bad_arguments_raise():
    with pytest.raises(KeyError, match="paper-nominal"):
        gym.make(ENV_ID, scenario="nope")
    with pytest.raises(TypeError):
        gym.make(ENV_ID, params={"mass": 2.0})
    with pytest.raises(ValueError, match="multiple"):
        gym.make(ENV_ID, scenario=dataclasses.replace(SCENARIOS["paper"], physics_step=0.003))
    with pytest.raises(ValueError, match="mass_scale"):
        dataclasses.replace(SCENARIOS["paper"], mass_scale=(0.0, 1.0))
    with pytest.raises(ValueError, match="alpha"):
        NPBSSMGains(alpha=2.5)
    with pytest.raises(ValueError, match="0 < l, r < 1"):
        ObserverGains(r=1.5)
    with pytest.raises(TypeError):
        NPBSSM(gym.make("uavgym/QuadrotorAttitude-v0").unwrapped.control_spec)


def test_free_fall_terminates_with_a_reason_and_finite_observation():
    env = gym.make(ENV_ID, scenario="paper-nominal")
    env.reset(seed=0)
    for k in range(1, 2000):
        obs, reward, terminated, truncated, info = env.step(-np.ones(4, np.float32))  # rotors stopped
        if terminated:
            break
    assert terminated and "position" in info["termination"] and reward == -1.0
    assert np.all(np.isfinite(obs))
    # 20 m below the reference after ~sqrt(2 * 15 / 9.8) s of free fall from 5.4 m below it
    assert 1.5 < info["time"] < 2.5


def test_full_tilt_torque_terminates_through_the_attitude_bound():
    env = gym.make(ENV_ID, scenario="paper-nominal")
    env.reset(seed=0)
    for _ in range(500):
        _, _, terminated, _, info = env.step(np.array([-1.0, 0.0, -1.0, 1.0], np.float32))
        if terminated:
            break
    assert terminated and ("attitude" in info["termination"] or "rate" in info["termination"])


def test_wrap_angle():
    np.testing.assert_allclose(wrap_angle(np.array([0.0, np.pi + 0.1, -np.pi - 0.1, 10 * np.pi])),
                               [0.0, -np.pi + 0.1, np.pi - 0.1, 0.0], atol=1e-12)


# ---------------------------------------------------------------- controllers in closed loop


@pytest.mark.parametrize("name", ["paper", "itbssm", "abs", "evbssm", "clbs"])
def test_each_controller_keeps_the_vehicle_bounded_on_paper_nominal(name):
    r = run("paper-nominal", name)
    assert r["termination"] is None and r["steps"] == 4000
    e = r["tracking_error"]
    assert np.all(np.isfinite(e))
    assert np.max(np.linalg.norm(e[:, :3], axis=1)) < 12.0  # the climb overshoots, but nothing runs away
    assert np.all(np.abs(r["attitude"][:, :2]) < plant.MAX_TILT)
    t = r["time"]
    late = t >= 15.0
    # after the transient every controller tracks the helix: measured worst (NPBSSM z) ~0.27 m
    assert np.max(np.abs(e[late, :3])) < 0.4
    assert np.all(r["applied_input"] <= P.thrust_max) and np.all(r["applied_input"] >= P.thrust_min)


def test_npbssm_observer_estimates_the_lumped_disturbance():
    r = run("paper", "paper")
    te = r["estimate_time"]
    assert r["estimate"].shape == (4000, 6)
    err = metrics.estimation_error_rms(te, r["estimate"][:, :3], r["disturbance"][:-1, :3], t_from=6.0)
    # measured ~0.018 m/s^2 against an RMS disturbance of 0.68 m/s^2; a zero estimate would give 0.68
    assert np.all(err < 0.05)
    m = gym.make(ENV_ID, scenario="paper").unwrapped.episode_metrics(r)
    assert all(np.isfinite(m[k]) for k in ("rmse_x_m", "rmse_y_m", "rmse_z_m", "rmse_psi_rad", "sdte_m"))
    assert m["rmse_x_m"] < 0.1 and m["sdte_m"] < 0.1


def test_residual_zero_action_reproduces_the_expert():
    res = gym.make(RESIDUAL_ID, scenario="paper")
    res.reset(seed=0)
    for _ in range(30):
        _, _, _, _, info_r = res.step(np.zeros(4, np.float32))
    env = gym.make(ENV_ID, scenario="paper")
    c = make_controller(ENV_ID, "paper", env.unwrapped.control_spec)
    c.reset(seed=0)
    env.reset(seed=0)
    for _ in range(30):
        u = c.act(env.unwrapped.measurement)[0]
        _, _, _, _, info = env.step(np.clip(env.unwrapped.control_spec.normalize(u), -1, 1).astype(np.float32))
    np.testing.assert_array_equal(info_r["position"], info["position"])
