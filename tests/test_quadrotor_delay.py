"""uavgym/QuadrotorDelay-v0 (paper 002): the env (the contract every env meets is tests/test_env_contract.py),
the plant, and the controllers' defining properties (exact predictor, UDE follows the reference model)."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401
from baselines import controller_names, make_controller
from baselines.quadrotor_delay import (
    DelayPID, OriginalUDE, PredictorUDE, SaturatedPD, axis_matrices, reference_model_response,
)
from uavgym.control import Controller, Measurement
from uavgym.effects.delay import TimeDelay
from uavgym.effects.disturbances import StepDisturbance
from uavgym.plants.quadrotor_delay import GRAVITY, QuadrotorParams, quadrotor_derivatives, rotor_speed_sum
from uavgym.scenarios.quadrotor_delay import SCENARIOS

ENV_ID = "uavgym/QuadrotorDelay-v0"
RESIDUAL_ID = "uavgym/QuadrotorDelay-Residual-v0"


def make(**kwargs):
    return gym.make(ENV_ID, **kwargs)


# ---------------------------------------------------------------- conformance


def test_spaces_per_scenario():
    assert make(scenario="siso").action_space.shape == (1,)
    assert make(scenario="siso").observation_space.shape == (5,)
    env = make()
    assert env.unwrapped.scenario.name == "paper-hover"
    assert env.action_space.shape == (4,) and env.observation_space.shape == (20,)
    assert env.unwrapped.control_spec.dt == 0.01
    assert make(scenario="flight").unwrapped.control_spec.dt == 0.0025


# ---------------------------------------------------------------- randomisation and bad values


def test_different_seeds_draw_different_initial_states_and_gusts():
    infos = []
    for seed in (0, 1):
        env = make(scenario="randomized")
        _, first = env.reset(seed=seed)
        for _ in range(30):
            *_, last = env.step(np.zeros(env.action_space.shape, np.float32))
        infos.append((first, last))
    assert not np.allclose(infos[0][0]["state"], infos[1][0]["state"])  # initial state
    assert not np.allclose(infos[0][1]["disturbance"], infos[1][1]["disturbance"])  # gusts


def test_bad_scenario_values_raise():
    with pytest.raises(ValueError, match="omega_c"):
        dataclasses.replace(SCENARIOS["siso"], omega_c=(5.0, 5.0))
    with pytest.raises(ValueError, match="gain_scale"):
        dataclasses.replace(SCENARIOS["siso"], gain_scale=(0.0, 1.0))
    with pytest.raises(ValueError, match="mass"):
        QuadrotorParams(mass=0.0)
    with pytest.raises(ValueError, match="h > 0"):
        DelayPID(make(scenario=dataclasses.replace(SCENARIOS["siso"], delay=TimeDelay())).unwrapped.control_spec)


# ---------------------------------------------------------------- plant


def test_trim_action_holds_hover_and_thrust_range():
    sc = dataclasses.replace(SCENARIOS["paper-hover"], gust=None)
    env = make(scenario=sc)
    env.reset(seed=0)
    spec = env.unwrapped.control_spec
    trim = spec.normalize(np.array([0, 0, 0, 0.65 * GRAVITY])).astype(np.float64)
    for _ in range(50):
        _, _, _, _, info = env.step(trim)
    np.testing.assert_allclose(info["state"], 0.0, atol=1e-9)
    assert spec.input_low[3] == 0.0 and spec.input_high[3] == pytest.approx(2 * 0.65 * GRAVITY)
    _, _, _, _, info = env.step(np.array([0, 0, 0, -1.0], np.float32))
    assert info["applied_input"][3] == 0.0


def test_gyroscopic_term_appears_with_the_yaw_torque():
    p = QuadrotorParams()
    hover = np.array([[0.0, 0.0, 0.0, p.mass * GRAVITY]])
    assert abs(rotor_speed_sum(hover, p)[0]) < 1e-9
    yaw = np.array([[0.0, 0.0, 0.05, p.mass * GRAVITY]])
    omega = rotor_speed_sum(yaw, p)[0]
    assert omega > 50.0  # rad/s: the CCW pair spins faster
    # theta_dd = (J_r Omega phi_dot) / I_y for a pure roll rate (eq. 32)
    x = np.zeros((1, 8))
    x[0, 3] = 1.0
    xd = quadrotor_derivatives(x, yaw * 0, np.zeros((1, 4)), p.I, p.mass, p.rotor_inertia, np.array([omega]))
    assert xd[0, 4] == pytest.approx(p.rotor_inertia * omega / p.inertia[1], rel=1e-12)
    assert xd[0, 7] == pytest.approx(-GRAVITY)


# ---------------------------------------------------------------- controllers


def test_registry_names_the_four_controllers():
    assert controller_names(ENV_ID) == ["paper", "ude", "pid", "satpd"]
    spec = make(scenario="siso").unwrapped.control_spec
    for name in controller_names(ENV_ID):
        assert isinstance(make_controller(ENV_ID, name, spec), Controller)
    with pytest.raises(TypeError, match="DelayModel"):
        PredictorUDE(gym.make("uavgym/QuadrotorAttitude-v0").unwrapped.control_spec)


def test_control_law_gains_solve_eq_9():
    mt = axis_matrices(133.0, 5.0)
    np.testing.assert_allclose(mt["A"] - mt["B"] @ mt["F"], mt["Am"], atol=1e-12)
    np.testing.assert_allclose(mt["B"] @ mt["M"], mt["Bm"], atol=1e-12)


def test_predictor_is_exact_for_a_perfect_model_and_no_disturbance():
    # input delay 70 ms and measurement delay 30 ms: the prediction made at step k is the state at k + d1
    sc = dataclasses.replace(SCENARIOS["siso"], load=None, delay=TimeDelay(input=0.07, output=0.03))
    env = make(scenario=sc)
    env.reset(seed=0)
    ctrl = PredictorUDE(env.unwrapped.control_spec, 1)
    rng = np.random.default_rng(1)
    predictions, states, measured = [], [], []
    for _ in range(120):
        m = env.unwrapped.measurement
        ctrl.act(m)  # updates the predictor from m.last_input and m.y
        predictions.append(ctrl.prediction[0, 0].copy())
        measured.append(m.y[0].copy())
        _, _, _, _, info = env.step(rng.uniform(-0.3, 0.3, 1).astype(np.float32))  # random inputs, not the law
        states.append(info["state"])
    d1 = 7
    pred = np.array(predictions)[1:-d1]  # prediction at k of x_{k+d1}
    truth = np.array(states)[d1:-1]  # states[j] = x_{j+1}
    np.testing.assert_allclose(pred, truth, rtol=0, atol=1e-12)
    # and the delay matters: the raw measurement is far from that state
    assert np.max(np.abs(np.array(measured)[1:-d1] - truth)) > 1e-2


def _siso_run(ctrl_cls, sc, **kw):
    env = make(scenario=sc)
    env.reset(seed=0)
    ctrl = ctrl_cls(env.unwrapped.control_spec, 1, **kw)
    ys, refs = [env.unwrapped.batch.x[0, 0]], [env.unwrapped.measurement.reference[0, 0, 0]]
    for _ in range(sc.num_steps):
        m = env.unwrapped.measurement
        u = ctrl.act(m)[0]
        _, _, te, tr, info = env.step(np.clip(env.unwrapped.control_spec.normalize(u), -1, 1))
        ys.append(info["output"][0])
        refs.append(env.unwrapped.measurement.reference[0, 0, 0])
        assert not te
    return np.array(ys), np.array(refs)


def test_ude_with_no_delay_follows_the_reference_model():
    sc = dataclasses.replace(SCENARIOS["siso"], delay=TimeDelay(), load=None, duration=4.0)
    y, r = _siso_run(PredictorUDE, sc)
    ym = reference_model_response(r[:-1], 5.0, 0.01, 0)
    assert np.max(np.abs(y[:-1] - ym)) < 2e-3  # measured 8e-4 (1 % of the 0.2 rad step: discretisation)
    assert np.max(np.abs(ym)) > 0.19  # the step really happened
    # with 50 % more plant gain and a load step, the UDE still keeps the plant on the reference model ...
    hard = dataclasses.replace(sc, gain_scale=(1.5, 1.5), load=StepDisturbance((-2.0,), 2.0))
    y, r = _siso_run(PredictorUDE, hard)
    assert np.max(np.abs(y[:-1] - ym)) < 0.015  # measured 0.008
    # ... which the same law without its UDE (T_f -> infinity: u_w stays 0) does not
    y, r = _siso_run(PredictorUDE, hard, filter_time=np.array([1e9]))
    assert np.max(np.abs(y[:-1] - ym)) > 0.04  # measured 0.053


def test_original_ude_goes_unstable_where_the_predictor_does_not():
    sc = dataclasses.replace(SCENARIOS["siso"], delay=TimeDelay(input=0.07), duration=4.0)
    y, r = _siso_run(PredictorUDE, sc)
    assert np.max(np.abs(y[200:] - 0.2)) < 0.01
    env = make(scenario=sc)
    env.reset(seed=0)
    ctrl = OriginalUDE(env.unwrapped.control_spec, 1)
    peak = 0.0
    for _ in range(sc.num_steps):
        u = ctrl.act(env.unwrapped.measurement)[0]
        _, _, te, _, info = env.step(np.clip(env.unwrapped.control_spec.normalize(u), -1, 1))
        peak = max(peak, abs(info["output"][0] - 0.2))
        if te:
            break
    assert peak > 0.2  # an oscillation twice the step, growing


def test_saturated_pd_bounds_its_acceleration():
    spec = make().unwrapped.control_spec
    c = SaturatedPD(spec, 1)
    y = np.zeros((1, 8))
    y[0, 0], y[0, 3] = 1.0, 10.0  # large roll error and rate: both saturations active
    m = Measurement(np.zeros(1), y, np.zeros((1, 3, 4)), np.zeros((1, 4)), np.ones(1, bool))
    u = c.act(m)[0]
    assert u[0] == pytest.approx(-(4.0 + 5.0) * 7.5e-3)  # -(b1 + b2) / b, b = 1 / I_x

