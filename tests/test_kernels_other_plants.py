"""The compiled kernels of the 6-DOF and delay plants against the numpy models (to 1e-12) and against their
Python source, and the shortcuts that come with them (fixed starts, kept observations, also the fixed-wing batch's) against the
per-copy code."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401
from uavgym import kernels
from uavgym.rewards import TrackingReward
from uavgym.scenarios.quadrotor_trajectory import SCENARIOS as TRAJECTORY_SCENARIOS
from uavgym.scenarios import fixed_wing_attitude as fixed_wing_attitude_scenarios
from uavgym.scenarios.quadrotor_delay import SCENARIOS as DELAY_SCENARIOS

FIXED_WING_NOISY = dataclasses.replace(fixed_wing_attitude_scenarios.SCENARIOS["randomized"], name="noisy",
                                       measurement_noise=(1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2))
"""The fixed-wing batch keeps the observation it builds in its step from the noisy measurement too."""

needs_kernels = pytest.mark.skipif(not kernels.enabled(), reason="numba kernels are off (UAVGYM_NUMBA=0 or no numba)")


def _run(env_id, scenario, use_kernel, dim, reward=None, steps=300, seed=3):
    kwargs = {} if reward is None else {"reward": reward}
    env = gym.make(env_id, scenario=scenario, **kwargs).unwrapped
    env.batch.use_kernel = use_kernel
    rng = np.random.default_rng(seed)
    out = [env.reset(seed=seed)]
    for _ in range(steps):  # small random actions about hover (-0.02): episodes run, some diverge
        a = (0.3 * rng.uniform(-1, 1, dim) - 0.02).astype(np.float32)
        obs, r, te, tr, info = env.step(a)
        out.append((obs, dict(info, reward=r, terminated=te, truncated=tr)))
        if te or tr:
            out.append(env.reset())
    return out


def _assert_close(compiled, numpy_path):
    assert len(compiled) == len(numpy_path)
    for (o1, i1), (o2, i2) in zip(compiled, numpy_path):
        assert o1.dtype == o2.dtype == np.float32
        np.testing.assert_allclose(o1, o2, rtol=1e-6, atol=1e-6)
        assert i1.keys() == i2.keys()
        for key in i1:
            if isinstance(i1[key], str):
                assert i1[key] == i2[key]
            else:
                assert np.asarray(i1[key]).dtype == np.asarray(i2[key]).dtype, key
                np.testing.assert_allclose(i1[key], i2[key], rtol=1e-12, atol=1e-12, err_msg=key)


@needs_kernels
@pytest.mark.parametrize("perturbation", [None, "step-disturbance", "mass+30"])
def test_trajectory_step_kernel_matches_the_numpy_model(perturbation):
    """One period of the compiled step against the documented model (plants.quadrotor_trajectory, numpy) under the
    integrator, the thrust saturation, the rotor mapping and the envelope, from random states and commands."""
    from uavgym.effects.saturation import saturate_about
    from uavgym.envs.quadrotor_trajectory import QuadrotorTrajectoryBatch
    from uavgym.integrators import integrate_zoh
    from uavgym.perturbations import perturb
    from uavgym.plants import quadrotor_trajectory as plant
    from uavgym.scenarios.quadrotor_trajectory import get_scenario

    scenario = get_scenario("randomized") if perturbation is None else perturb(get_scenario("randomized"), perturbation)
    n = 300
    batch = QuadrotorTrajectoryBatch(scenario, n, TrackingReward())
    batch.reset([np.random.default_rng(i) for i in range(n)], range(n))
    rng = np.random.default_rng(1)
    batch.x = np.concatenate([rng.uniform(-3, 3, (n, 3)), rng.uniform(-1.4, 1.4, (n, 3)), rng.uniform(-3, 3, (n, 3)),
                              rng.uniform(-25, 25, (n, 3))], axis=1)
    batch.step_count[:] = rng.integers(0, 3000, n)
    batch.t = batch.step_count * batch.dt
    command = rng.uniform(-1, 11, (n, 4))
    x0, t0, p = batch.x.copy(), batch.t.copy(), scenario.plant
    applied, saturated = saturate_about(command, batch.input_center, batch.input_half)
    body = plant.thrusts_to_inputs(applied, p.arm_length, p.drag_coefficient)
    expected = integrate_zoh(
        lambda x, tau: plant.derivatives(x, body, batch.disturbance.value(t0 + tau), batch.mass, batch.J, p.gravity),
        x0, batch.dt, batch.substeps,
    )
    _, code, _, info = batch.step(command)
    np.testing.assert_allclose(batch.x, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(info["body_input"], body, rtol=1e-12, atol=1e-12)
    assert info["saturated"].tolist() == saturated.tolist()
    np.testing.assert_allclose(info["disturbance"], batch.disturbance.value(batch.t), rtol=1e-12, atol=1e-12)
    tilt = (np.abs(expected[:, 3:5]) > plant.MAX_TILT).any(axis=1)
    fast = (np.abs(expected[:, 9:12]) > plant.MAX_RATE).any(axis=1)
    far = np.linalg.norm(info["tracking_error"][:, :3], axis=1) > plant.MAX_POSITION_ERROR
    assert code.tolist() == np.where(tilt, 2, np.where(fast, 3, np.where(far, 4, 0))).tolist()
    np.testing.assert_allclose(batch.current_observation(), batch.observation(batch.measurement()), rtol=1e-5, atol=1e-6)


@needs_kernels
@pytest.mark.parametrize("scenario", sorted(TRAJECTORY_SCENARIOS))
@pytest.mark.parametrize("shape", ["rational", "exponential"])
def test_trajectory_compiled_step_matches_its_python_source(scenario, shape):
    reward = TrackingReward(error_scale=0.1, error_shape=shape)
    env_id = "uavgym/QuadrotorTrajectory-v0"
    _assert_close(_run(env_id, scenario, True, 4, reward), _run(env_id, scenario, False, 4, reward))


@needs_kernels
def test_trajectory_compiled_step_matches_its_python_source_when_the_state_diverges():
    from uavgym.plants.quadrotor_trajectory import QuadrotorParams

    env_id = "uavgym/QuadrotorTrajectory-v0"
    params = QuadrotorParams(thrust_max=1e300)
    results = []
    for use_kernel in (True, False):
        env = gym.make(env_id, scenario="paper-nominal", params=params).unwrapped
        env.batch.use_kernel = use_kernel
        env.reset(seed=0)
        for _ in range(5):
            obs, reward, terminated, _, info = env.step(np.array([1.0, -1.0, 1.0, -1.0], np.float32))
            if terminated:
                break
        assert terminated and reward == -1.0 and np.all(np.isfinite(obs))
        results.append(info["termination"])
    assert results[0] == results[1]


@needs_kernels
def test_trajectory_compiled_step_without_disturbance_matches_its_python_source():
    from uavgym.scenarios.quadrotor_trajectory import get_scenario

    scenario = dataclasses.replace(get_scenario("randomized"), name="calm", disturbance=None)
    env_id = "uavgym/QuadrotorTrajectory-v0"
    _assert_close(_run(env_id, scenario, True, 4), _run(env_id, scenario, False, 4))


@needs_kernels
@pytest.mark.parametrize("scenario", sorted(DELAY_SCENARIOS))
def test_delay_integrate_kernel_matches_the_numpy_step(scenario):
    env_id = "uavgym/QuadrotorDelay-v0"
    dim = DELAY_SCENARIOS[scenario].channels
    _assert_close(_run(env_id, scenario, True, dim), _run(env_id, scenario, False, dim))


@needs_kernels
def test_delay_integrate_kernel_matches_the_numpy_integrator():
    from uavgym.integrators import integrate_zoh
    from uavgym.kernels import quadrotor_delay as kernel
    from uavgym.plants import quadrotor_delay as plant

    rng = np.random.default_rng(0)
    n, p = 500, plant.QuadrotorParams()
    x = np.concatenate([rng.uniform(-1.1, 1.1, (n, 3)), rng.uniform(-20, 20, (n, 3)), rng.uniform(-5, 5, (n, 2))], axis=1)
    u = rng.uniform(p.input_low, p.input_high, (n, 4))
    w = rng.normal(0.0, 0.05, (n, 4))
    inertia = p.I * rng.uniform(0.8, 1.25, (n, 3))
    mass = p.mass * rng.uniform(0.8, 1.25, n)
    omega_r = plant.rotor_speed_sum(u, p)
    expected = integrate_zoh(
        lambda xx, tau: plant.quadrotor_derivatives(xx, u, w, inertia, mass, p.rotor_inertia, omega_r), x, 0.01, 2
    )
    out = np.empty_like(x)
    kernel.integrate_quadrotor(x, u, w, inertia, mass, p.rotor_inertia * omega_r, out, 0.01, 2)
    np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("scenario", ["paper", "paper-nominal"])
def test_trajectory_fixed_start_sets_what_the_per_copy_draws_set(scenario):
    from uavgym.envs.quadrotor_trajectory import DEFAULT_REWARD, QuadrotorTrajectoryBatch
    from uavgym.scenarios.quadrotor_trajectory import get_scenario

    fast = QuadrotorTrajectoryBatch(get_scenario(scenario), 5, DEFAULT_REWARD)
    slow = QuadrotorTrajectoryBatch(get_scenario(scenario), 5, DEFAULT_REWARD)
    slow._draws_nothing = False  # the per-copy loop
    rows = np.array([0, 2, 3])
    rngs = [np.random.default_rng(i) for i in rows]
    states = [r.bit_generator.state for r in rngs]
    fast.reset(rngs, rows)
    slow.reset([np.random.default_rng(i) for i in rows], rows)
    assert [r.bit_generator.state for r in rngs] == states and fast._draws_nothing  # nothing drawn
    for name in ("x", "reference_params", "mass", "J", "t", "step_count", "last_input", "first"):
        assert getattr(fast, name).tobytes() == getattr(slow, name).tobytes(), name
    if fast.disturbance is not None:
        assert fast.disturbance.params.tobytes() == slow.disturbance.params.tobytes()
    randomized = QuadrotorTrajectoryBatch(get_scenario("randomized"), 2, DEFAULT_REWARD)
    randomized.reset([np.random.default_rng(0), np.random.default_rng(1)], [0, 1])
    assert randomized._draws_nothing is False


@pytest.mark.parametrize("env_id, scenario", [("uavgym/QuadrotorTrajectory-v0", None), ("uavgym/QuadrotorDelay-v0", None),
                                              ("uavgym/FixedWingAttitude-v0", "turbulence-severe"),
                                              ("uavgym/FixedWingAttitude-v0", FIXED_WING_NOISY)])
def test_kept_observation_is_the_observation_of_the_measurement(env_id, scenario):
    kwargs = {} if scenario is None else {"scenario": scenario}
    envs = gym.make_vec(env_id, num_envs=6, vectorization_mode="vector_entry_point", **kwargs)
    envs.reset(seed=1)
    batch = envs.unwrapped.batch
    rng = np.random.default_rng(0)
    for k in range(30):
        envs.step(rng.uniform(-1, 1, (6,) + envs.single_action_space.shape).astype(np.float32))
        if k % 7 == 3:
            envs.reset(options={"reset_mask": np.array([True, False, True, False, False, True])})
        kept = batch.current_observation()
        direct = batch.observation(batch.measurement())
        assert kept.tobytes() == direct.tobytes(), k
