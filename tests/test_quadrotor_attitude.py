"""The gymnasium env ``uavgym/QuadrotorAttitude-v0``: spaces, seeding, info, errors, episode end (the
contract every env meets, check_env included, is tests/test_env_contract.py)."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import uavgym
from uavgym.envs.quadrotor_attitude import EXPERT_ERROR
from uavgym.plants.quadrotor_attitude import MAX_RATE, MAX_TILT, AttitudeParams
from uavgym.scenarios.quadrotor_attitude import SCENARIOS, AttitudeScenario

ENV_ID = "uavgym/QuadrotorAttitude-v0"
STEP_INFO_KEYS = {
    "time", "attitude", "rate", "reference", "tracking_error", "disturbance",
    "applied_input", "commanded_input", "saturated",
}
TRUTH_KEYS = {"time", "attitude", "rate", "reference", "tracking_error", "disturbance"}


def make(**kwargs):
    return gym.make(ENV_ID, **kwargs)


# ---------------------------------------------------------------- conformance


def test_spaces_and_registration():
    env = make()
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    assert env.observation_space.shape == (21,) and env.observation_space.dtype == np.float32
    assert env.spec.max_episode_steps is None  # the env truncates itself at the scenario duration
    assert all(s.num_steps == 2000 for s in SCENARIOS.values())


# ---------------------------------------------------------------- determinism


def _trajectory(scenario, seed, steps=50):
    env = make(scenario=scenario)
    env.action_space.seed(123)
    obs, info = env.reset(seed=seed)
    record = [(obs, 0.0, False, False, info)]
    for _ in range(steps):
        out = env.step(env.action_space.sample())
        record.append(out)
        if out[2] or out[3]:
            break
    return record


def test_reset_with_same_seed_on_one_env_repeats_the_episode():
    env = make(scenario="randomized")
    first, _ = env.reset(seed=11)
    env.step(np.full(3, 0.3, np.float32))
    again, _ = env.reset(seed=11)
    assert first.tobytes() == again.tobytes()


def test_different_seed_gives_different_randomized_initial_state():
    s = SCENARIOS["randomized"]
    states = []
    for seed in (0, 1, 2):
        _, info = make(scenario="randomized").reset(seed=seed)
        att, rate = info["attitude"], info["rate"]
        # inside the documented spread around the paper's initial state
        assert np.all(np.abs(att - np.asarray(s.initial_attitude)) <= s.initial_attitude_spread)
        assert np.all(np.abs(rate - np.asarray(s.initial_rate)) <= s.initial_rate_spread)
        states.append(np.concatenate([att, rate]))
    for i in range(3):
        for j in range(i + 1, 3):
            assert np.min(np.abs(states[i] - states[j])) > 0  # every entry is redrawn
    # and the disturbance is redrawn too
    d0 = _trajectory("randomized", seed=0, steps=5)[-1][4]["disturbance"]
    d1 = _trajectory("randomized", seed=1, steps=5)[-1][4]["disturbance"]
    assert not np.allclose(d0, d1)


def test_paper_initial_state_is_fixed():
    for seed in (0, 1):
        obs, info = make(scenario="paper").reset(seed=seed)
        np.testing.assert_array_equal(info["attitude"], [0.1, 0.05, -0.05])
        np.testing.assert_array_equal(info["rate"], [0.0, 0.0, 0.0])
        np.testing.assert_allclose(obs[:3], np.array([0.1, 0.05, -0.05]) / 0.5, rtol=1e-6)


# ---------------------------------------------------------------- episode end


def test_truncates_at_exactly_2000_steps():
    # "nominal" has no disturbance and starts at rest, so zero torque keeps it still for the whole episode
    env = make(scenario="nominal")
    base = env.unwrapped
    env.reset(seed=0)
    zero = np.zeros(3, np.float32)
    step = base.step  # the env's own truncation (the TimeLimit wrapper would stop at 2000 too)
    for k in range(1, 2001):
        _, _, terminated, truncated, info = step(zero)
        assert not terminated
        if truncated:
            break
    assert k == 2000
    assert info["time"] == pytest.approx(20.0, abs=1e-9)


def test_short_scenario_truncates_at_its_duration():
    scenario = dataclasses.replace(SCENARIOS["nominal"], name="short", duration=0.25)
    env = make(scenario=scenario)
    env.reset(seed=0)
    flags = [env.step(np.zeros(3, np.float32))[3] for _ in range(25)]
    assert flags == [False] * 24 + [True]


def _push(env, action, max_steps=500):
    obs, _ = env.reset(seed=0)
    for k in range(1, max_steps + 1):
        obs, reward, terminated, truncated, info = env.step(np.asarray(action, np.float32))
        assert np.all(np.isfinite(obs))
        if terminated or truncated:
            return k, obs, reward, terminated, info
    raise AssertionError("episode did not end")


def test_tilt_bound_terminates():
    # full roll torque at the default 0.8 N m: phi crosses 1.2 rad after ~0.24 s at ~9 rad/s
    k, obs, reward, terminated, info = _push(make(scenario="nominal"), [1.0, 0.0, 0.0])
    assert terminated
    assert "attitude" in info["termination"]
    assert abs(info["attitude"][0]) > MAX_TILT
    assert np.all(np.abs(info["rate"]) < MAX_RATE)
    assert 20 <= k <= 30
    assert reward == -1.0


def test_rate_bound_terminates():
    # 50 N m: the roll rate passes 30 rad/s long before the tilt bound
    k, obs, _, terminated, info = _push(make(scenario="nominal", params=AttitudeParams(torque_limit=50.0)), [1.0, 0, 0])
    assert terminated
    assert "rate" in info["termination"]
    assert abs(info["rate"][0]) > MAX_RATE
    assert k < 5


def test_non_finite_state_terminates_with_finite_observation():
    env = make(scenario="nominal", params=AttitudeParams(torque_limit=1e300))
    k, obs, reward, terminated, info = _push(env, [1.0, 1.0, 1.0])
    assert terminated
    assert "non-finite" in info["termination"]
    assert not np.all(np.isfinite(info["rate"]))
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)


def test_paper_disturbance_without_control_diverges_through_tilt():
    # with zero torque the 0.5 N m roll disturbance tips the vehicle over in well under a second
    k, obs, _, terminated, info = _push(make(scenario="paper"), [0.0, 0.0, 0.0])
    assert terminated and "attitude" in info["termination"]
    assert k < 100


# ---------------------------------------------------------------- info, observation, reward


def test_reset_info_holds_the_truth():
    obs, info = make().reset(seed=0)
    assert TRUTH_KEYS <= info.keys()
    assert info["time"] == 0.0
    np.testing.assert_array_equal(info["tracking_error"], info["attitude"] - info["reference"])
    np.testing.assert_array_equal(obs[15:18], 0.0)  # no torque applied yet


def test_step_info_keys_and_values():
    env = make(scenario="paper")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for k in range(1, 31):
        action = rng.uniform(-1, 1, 3).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        assert STEP_INFO_KEYS <= info.keys()
        assert "termination" not in info
        t = info["time"]
        assert t == pytest.approx(0.01 * k, abs=1e-12)
        np.testing.assert_array_equal(info["tracking_error"], info["attitude"] - info["reference"])
        np.testing.assert_allclose(info["reference"], [0.2 * np.sin(np.pi * t / 3), 0, 0], atol=1e-15)
        np.testing.assert_allclose(
            info["disturbance"], [0.5 * np.sin(t), 0.3 * np.cos(0.5 * t), 0.4 * np.sin(0.8 * t)], atol=1e-15
        )
        tau = np.clip(action.astype(np.float64) * 0.8, -0.8, 0.8)
        np.testing.assert_allclose(info["applied_input"], tau, rtol=0, atol=1e-12)
        np.testing.assert_allclose(info["commanded_input"], tau, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(info["saturated"], np.zeros(3, bool))
        # observation layout of the docstring
        np.testing.assert_allclose(obs[0:3], info["attitude"] / 0.5, rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(obs[3:6], info["rate"] / 2.0, rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(obs[6:9], info["reference"] / 0.5, rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(obs[12:15], info["tracking_error"] / 0.05, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(obs[15:18], tau / 0.8, rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(obs[18:21], np.arcsinh(info["tracking_error"] / EXPERT_ERROR), rtol=1e-6, atol=1e-6)
        # reward formula of uavgym.rewards (no saturated axis here)
        e = info["tracking_error"]
        q = np.mean((e / EXPERT_ERROR) ** 2)
        expected = 1.0 - ((q / (1.0 + q) + q / (1e4 + q)) / 2 + 0.01 * np.mean((tau / 0.8) ** 2)) / 1.11
        assert reward == pytest.approx(expected, rel=1e-9)


def test_applied_input_saturation_and_custom_limit():
    env = make(scenario="paper", params=AttitudeParams(torque_limit=0.5))
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.array([1.0, -1.0, 0.5], np.float32))
    np.testing.assert_allclose(info["applied_input"], [0.5, -0.5, 0.25], atol=1e-12)
    np.testing.assert_array_equal(info["saturated"], [True, True, False])
    e = info["tracking_error"]
    q = np.mean((e / EXPERT_ERROR) ** 2)
    expected = 1.0 - ((q / (1.0 + q) + q / (1e4 + q)) / 2 + 0.01 * np.mean(np.array([1.0, 1.0, 0.25])) + 0.1 * 2 / 3) / 1.11
    assert reward == pytest.approx(expected, rel=1e-9)
    # float32 rounding just past the bound is accepted and clipped to tau_bar
    _, _, _, _, info = env.step(np.array([1.0 + 1e-7, 0.0, -1.0 - 1e-7]))
    np.testing.assert_array_equal(info["applied_input"], [0.5, 0.0, -0.5])


def test_constant_torque_through_the_env_matches_the_analytic_motion():
    # from rest at zero attitude, no disturbance: phi = tau / (2 J_xx) t^2 exactly (RK4 is exact for it)
    scenario = dataclasses.replace(SCENARIOS["nominal"], name="rest", initial_attitude=(0.0, 0.0, 0.0))
    env = make(scenario=scenario)
    env.reset(seed=0)
    a = 0.25
    for _ in range(40):
        _, _, _, _, info = env.step(np.array([a, 0.0, 0.0], np.float32))
    t = info["time"]
    alpha = float(np.float32(a)) * 0.8 / 0.021029
    np.testing.assert_allclose(info["attitude"], [0.5 * alpha * t**2, 0, 0], atol=1e-12)
    np.testing.assert_allclose(info["rate"], [alpha * t, 0, 0], atol=1e-12)


def test_measurement_matches_the_observation():
    env = make(scenario="paper")
    env.reset(seed=0)
    m = env.unwrapped.measurement
    assert m.first.tolist() == [True]
    obs, *_ = env.step(np.array([0.2, 0.1, -0.1], np.float32))
    m = env.unwrapped.measurement
    assert m.first.tolist() == [False] and m.y.shape == (1, 6) and m.reference.shape == (1, 3, 3)
    np.testing.assert_allclose(obs[:3], m.y[0, :3] / 0.5, rtol=1e-6)
    np.testing.assert_allclose(m.last_input[0], np.float32([0.2, 0.1, -0.1]) * 0.8, atol=1e-12)


# ---------------------------------------------------------------- bad inputs


@pytest.mark.parametrize(
    "kwargs", [dict(inertia=(0.0, 0.02, 0.04)), dict(inertia=(0.02, 0.02, -0.04)), dict(torque_limit=0.0),
               dict(torque_limit=-1.0)]
)
def test_non_positive_params_raise(kwargs):
    with pytest.raises(ValueError, match="inertia|torque_limit"):
        AttitudeParams(**kwargs)


def test_params_of_wrong_type_raise():
    with pytest.raises(TypeError):
        make(params={"torque_limit": 0.8})


def test_control_period_not_a_multiple_of_physics_step_raises():
    scenario = dataclasses.replace(SCENARIOS["paper"], physics_step=0.003)
    assert isinstance(scenario, AttitudeScenario)
    with pytest.raises(ValueError, match="multiple"):
        make(scenario=scenario)


def test_step_before_reset_raises():
    env = make()
    with pytest.raises(RuntimeError, match="reset"):
        env.unwrapped.step(np.zeros(3, np.float32))
    # through gym.make, gymnasium's order enforcing says the same
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(3, np.float32))


def test_render_mode_is_refused():
    from uavgym.envs.quadrotor_attitude import QuadrotorAttitudeEnv

    with pytest.raises(ValueError, match="render"):
        QuadrotorAttitudeEnv(render_mode="human")


def test_longer_scenario_is_not_cut_by_the_registered_time_limit():
    scenario = dataclasses.replace(SCENARIOS["nominal"], name="long", duration=20.5, initial_attitude=(0.0, 0.0, 0.0))
    assert scenario.num_steps == 2050
    env = make(scenario=scenario)
    env.reset(seed=0)
    zero = np.zeros(3, np.float32)
    for k in range(1, 2100):
        _, _, terminated, truncated, _ = env.step(zero)
        if terminated or truncated:
            break
    assert k == 2050
