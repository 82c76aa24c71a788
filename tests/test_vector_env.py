"""Native vector envs (uavgym.vector): registration, copy-by-copy equality with the single env, gymnasium's
autoreset conventions (checked against gymnasium's own SyncVectorEnv), the residual vector env, the SB3
adapter, and the compiled step against the numpy model and against its own Python source."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import uavgym  # noqa: F401
from uavgym import kernels
from uavgym.plants import quadrotor_attitude as plant
from uavgym.rewards import TrackingReward
from uavgym.rollout import rollout
from uavgym.scenarios.quadrotor_attitude import SCENARIOS, get_scenario
from uavgym.envs.quadrotor_attitude import QuadrotorAttitudeEnv
from uavgym.vector import ResidualVectorEnv, vector_env_class

QuadrotorAttitudeVectorEnv = vector_env_class(QuadrotorAttitudeEnv)

ENV_ID = "uavgym/QuadrotorAttitude-v0"
RESIDUAL_ID = "uavgym/QuadrotorAttitude-Residual-v0"
EXPERT = "baselines.quadrotor_attitude:FiniteTimeBackstepping"

# 20-step episodes force automatic resets within a short test
SHORT = dataclasses.replace(get_scenario("paper"), name="short", duration=0.2)
SHORT_RANDOM = dataclasses.replace(get_scenario("randomized"), name="short-randomized", duration=0.2)


def make_vec(env_id=ENV_ID, num_envs=3, **kwargs):
    return gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)


def actions(num_envs, steps, seed=0, push=True, dim=3):
    """Random actions; copy 0 pushes with its first input at the limit (full roll torque on the attitude
    plant, so it terminates (tilt) now and then)."""
    rng = np.random.default_rng(seed)
    out = rng.uniform(-1, 1, (steps, num_envs, dim)).astype(np.float32)
    if push:
        out[:, 0] = 0.0
        out[:, 0, 0] = 1.0
    return out


def assert_same_info(a, b, path="info"):
    """Two gymnasium vector infos are equal: same keys (masks included), dtypes, shapes and bits."""
    assert sorted(a) == sorted(b), (path, sorted(set(a) ^ set(b)))
    for key in a:
        if isinstance(a[key], dict):
            assert_same_info(a[key], b[key], f"{path}/{key}")
            continue
        x, y = np.asarray(a[key]), np.asarray(b[key])
        assert x.shape == y.shape, (path, key, x.shape, y.shape)
        if x.dtype == object:
            for u, v in zip(x, y):
                if isinstance(u, np.ndarray):
                    assert u.tobytes() == v.tobytes(), (path, key)
                else:
                    assert u == v, (path, key, u, v)
        else:
            assert x.dtype == y.dtype, (path, key, x.dtype, y.dtype)
            assert x.tobytes() == y.tobytes(), (path, key, x, y)


# ---------------------------------------------------------------- registration


def test_make_vec_returns_the_native_vector_env():
    envs = make_vec(num_envs=4)
    assert type(envs) is QuadrotorAttitudeVectorEnv
    assert envs.num_envs == 4
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert envs.single_observation_space == gym.make(ENV_ID).observation_space
    assert envs.observation_space.shape == (4, 21) and envs.action_space.shape == (4, 3)
    # without a vectorization mode, gymnasium picks the vector entry point too
    assert type(gym.make_vec(ENV_ID, num_envs=2)) is QuadrotorAttitudeVectorEnv
    residual = make_vec(RESIDUAL_ID, num_envs=2)
    assert type(residual) is ResidualVectorEnv
    assert residual.single_observation_space == gym.make(RESIDUAL_ID).observation_space
    assert residual.single_action_space == gym.make(RESIDUAL_ID).action_space


# ---------------------------------------------------------------- copy i == single env with seed s + i


@pytest.mark.parametrize("scenario", [SHORT, SHORT_RANDOM], ids=["short-paper", "short-randomized"])
def test_copy_i_is_the_single_env_with_seed_s_plus_i(scenario):
    n, seed, steps = 3, 11, 100
    params = plant.AttitudeParams(torque_limit=2.0)  # copy 0's full roll torque tips it over within an episode
    envs = make_vec(num_envs=n, scenario=scenario, params=params)
    singles = [gym.make(ENV_ID, scenario=scenario, params=params) for _ in range(n)]
    obs, infos = envs.reset(seed=seed)
    for i, env in enumerate(singles):
        o, info = env.reset(seed=seed + i)
        assert o.tobytes() == obs[i].tobytes()
        for key, value in info.items():
            np.testing.assert_array_equal(infos[key][i], value, err_msg=key)
    pending = np.zeros(n, dtype=bool)
    resets = terminations = 0
    for a in actions(n, steps):
        obs, reward, terminated, truncated, infos = envs.step(a)
        for i, env in enumerate(singles):
            if pending[i]:  # NextStep autoreset: this step reset copy i (the single env: reset() without a seed)
                o, info = env.reset()
                r, te, tr = 0.0, False, False
                resets += 1
            else:
                o, r, te, tr, info = env.step(a[i])
            assert o.tobytes() == obs[i].tobytes()
            assert (r, te, tr) == (reward[i], terminated[i], truncated[i])
            assert sorted(k for k in infos if not k.startswith("_") and infos[f"_{k}"][i]) == sorted(info)
            for key, value in info.items():
                if isinstance(value, str):
                    assert infos[key][i] == value
                else:
                    assert np.asarray(value).tobytes() == np.asarray(infos[key][i]).tobytes(), key
            terminations += te
        pending = terminated | truncated
    assert resets >= n * (steps // 21) and terminations >= 1


def test_copies_do_not_depend_on_n_or_threads():
    a = actions(2048, 6, push=False)
    small = make_vec(num_envs=3, scenario="randomized")
    large = make_vec(num_envs=2048, scenario="randomized", threads=2)
    o1, _ = small.reset(seed=5)
    o2, _ = large.reset(seed=5)
    assert o1.tobytes() == o2[:3].tobytes()
    for k in range(6):
        o1, r1, *_ = small.step(a[k, :3])
        o2, r2, *_ = large.step(a[k])
        assert o1.tobytes() == o2[:3].tobytes() and r1.tobytes() == r2[:3].tobytes()
    # and copy 2047 is the single env with seed 5 + 2047
    o, _ = gym.make(ENV_ID, scenario="randomized").reset(seed=5 + 2047)
    o2, _ = large.reset(seed=5)
    assert o.tobytes() == o2[2047].tobytes()


# ---------------------------------------------------------------- gymnasium's conventions, against SyncVectorEnv


def _compare_with_sync(env_id, mode, steps=70, num_envs=4, **kwargs):
    native = make_vec(env_id, num_envs=num_envs, autoreset_mode=mode, **kwargs)
    sync = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode}, **kwargs)
    assert native.metadata["autoreset_mode"] == sync.metadata["autoreset_mode"] == AutoresetMode(mode)
    o1, i1 = native.reset(seed=3)
    o2, i2 = sync.reset(seed=3)
    assert o1.tobytes() == o2.tobytes()
    assert_same_info(i1, i2)
    ends = 0
    ends_mask = np.zeros(num_envs, dtype=bool)
    for t, a in enumerate(actions(num_envs, steps, dim=native.single_action_space.shape[0])):
        if mode == "Disabled" and ends_mask.any():  # Disabled: the user resets the ended copies
            options = {"reset_mask": ends_mask.copy()}
            o1, i1 = native.reset(options=dict(options))
            o2, i2 = sync.reset(options=dict(options))
            assert o1.tobytes() == o2.tobytes()
            assert_same_info(i1, i2, f"reset {t}")
        r1, r2 = native.step(a), sync.step(a)
        assert r1[0].dtype == r2[0].dtype and r1[0].tobytes() == r2[0].tobytes(), t
        for j in (1, 2, 3):
            assert r1[j].dtype == r2[j].dtype and np.array_equal(r1[j], r2[j]), (t, j)
        assert_same_info(r1[4], r2[4], f"step {t}")
        ends_mask = r1[2] | r1[3]
        ends += int(ends_mask.sum())
    return ends


@pytest.mark.parametrize("mode", ["NextStep", "SameStep", "Disabled"])
def test_autoreset_matches_gymnasium_sync_vector_env(mode):
    assert _compare_with_sync(ENV_ID, mode, scenario=SHORT_RANDOM) >= 10
    # terminations every step: non-finite states, and the observation falls back to the last finite one
    _compare_with_sync(ENV_ID, mode, steps=8, scenario=SHORT, params=plant.AttitudeParams(torque_limit=1e300))


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
@pytest.mark.parametrize("action_repeat", [1, 3])
def test_residual_vector_env_matches_sync_vector_env_of_residual_wrappers(mode, action_repeat):
    ends = _compare_with_sync(RESIDUAL_ID, mode, steps=40, scenario=SHORT_RANDOM, action_repeat=action_repeat, beta=1.0)
    assert ends >= 4
    # diverging copies: the expert's non-finite input is not taken (the last one is kept)
    params = plant.AttitudeParams(torque_limit=1e300)
    _compare_with_sync(RESIDUAL_ID, mode, steps=8, scenario=SHORT, action_repeat=action_repeat, beta=1.0, params=params)


def test_disabled_autoreset_refuses_to_step_an_ended_copy():
    envs = make_vec(num_envs=2, scenario=SHORT, autoreset_mode="Disabled")
    envs.reset(seed=0)
    for _ in range(20):
        *_, truncated, _ = envs.step(np.zeros((2, 3), np.float32))
    assert truncated.all()
    with pytest.raises(RuntimeError, match="reset_mask"):
        envs.step(np.zeros((2, 3), np.float32))


# ---------------------------------------------------------------- residual vector env and the batched expert


def test_residual_vector_env_with_zero_action_is_the_expert_rollout():
    from baselines.quadrotor_attitude import FiniteTimeBackstepping

    scenario = dataclasses.replace(get_scenario("randomized"), name="two-seconds", duration=2.0)
    n, seed = 3, 21
    envs = make_vec(RESIDUAL_ID, num_envs=n, scenario=scenario)
    _, first = envs.reset(seed=seed)
    records = {k: [first[k]] for k in ("attitude", "rate", "tracking_error")}
    applied = []
    for _ in range(scenario.num_steps):
        _, _, terminated, truncated, infos = envs.step(np.zeros((n, 3), np.float32))
        for k in records:
            records[k].append(infos[k])
        applied.append(infos["applied_input"])
    assert truncated.all() and not terminated.any()
    for i in range(n):
        env = gym.make(ENV_ID, scenario=scenario)
        expert = FiniteTimeBackstepping(env.unwrapped.control_spec, 1)
        r = rollout(env, expert, seed=seed + i)
        for k in records:
            np.testing.assert_array_equal(np.stack(records[k])[:, i], r[k], err_msg=k)
        np.testing.assert_array_equal(np.stack(applied)[:, i], r["applied_input"])


def test_residual_vector_env_refuses_what_one_expert_cannot_do():
    with pytest.raises(ValueError, match="NextStep or SameStep"):
        make_vec(RESIDUAL_ID, num_envs=2, autoreset_mode="Disabled")
    envs = make_vec(RESIDUAL_ID, num_envs=2)
    with pytest.raises(ValueError, match="reset_mask"):
        envs.reset(options={"reset_mask": np.array([True, False])})


# ---------------------------------------------------------------- errors


def test_bad_inputs_raise_clear_errors():
    envs = make_vec(num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        envs.step(np.zeros((2, 3), np.float32))
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        envs.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="finite"):
        envs.step(np.full((2, 3), np.nan))
    with pytest.raises(ValueError, match="autoreset_mode"):
        make_vec(num_envs=2, autoreset_mode="Sometimes")
    with pytest.raises(ValueError, match="one seed per copy"):
        envs.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="num_envs"):
        QuadrotorAttitudeVectorEnv(num_envs=0)


# ---------------------------------------------------------------- the SB3 adapter


def test_sb3_adapter_trains_sac_for_200_steps():
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import VecMonitor

    from uavgym.vector.sb3 import SB3VecEnv

    venv = VecMonitor(SB3VecEnv(make_vec(RESIDUAL_ID, num_envs=4, scenario=SHORT, autoreset_mode="SameStep")))
    model = SAC("MlpPolicy", venv, learning_starts=40, batch_size=32, train_freq=1, seed=0, device="cpu",
                policy_kwargs=dict(net_arch=[16, 16]))
    model.learn(total_timesteps=200)
    assert model.num_timesteps == 200
    assert len(model.ep_info_buffer) > 0  # VecMonitor's episode statistics reached SB3


def test_sb3_adapter_refuses_next_step_autoreset():
    from uavgym.vector.sb3 import SB3VecEnv

    with pytest.raises(ValueError, match="SameStep"):
        SB3VecEnv(make_vec(num_envs=2))


@pytest.mark.parametrize("residual", [True, False])
def test_training_vec_env_is_the_dummy_vec_env_of_monitored_envs(residual, monkeypatch):
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    import uavgym.scenarios.quadrotor_attitude as scenarios
    from agents.config import RunConfig
    from agents.config import make_env
    from agents.training import make_training_vec_env

    monkeypatch.setitem(scenarios.SCENARIOS, "short-randomized", SHORT_RANDOM)
    config = RunConfig(n_envs=3, seed=4, residual=residual, train_scenario="short-randomized", beta=0.5)
    new = make_training_vec_env(config)
    assert isinstance(new, VecMonitor)
    old = DummyVecEnv([lambda: Monitor(make_env(config)) for _ in range(config.n_envs)])
    old.seed(config.seed)
    assert new.reset().tobytes() == old.reset().tobytes()
    dones = 0
    for a in actions(3, 50, seed=1):
        o1, r1, d1, i1 = new.step(a)
        o2, r2, d2, i2 = old.step(a)
        assert o1.tobytes() == o2.tobytes() and r1.tobytes() == r2.tobytes() and np.array_equal(d1, d2)
        for x, y in zip(i1, i2):
            assert x.keys() == y.keys()
            for key in x:
                if key == "episode":  # VecMonitor sums float32 rewards, Monitor float64 ones
                    assert x[key]["l"] == y[key]["l"]
                    assert x[key]["r"] == pytest.approx(y[key]["r"], rel=1e-5)
                else:
                    assert type(x[key]) is type(y[key]) and np.array_equal(x[key], y[key]), key
        for x, y in zip(new.venv.reset_infos, old.reset_infos):
            assert x.keys() == y.keys() and all(np.array_equal(x[k], y[k]) for k in x)
        dones += int(d1.sum())
    assert dones >= 6


# ---------------------------------------------------------------- compiled kernels against their numpy twins


needs_kernels = pytest.mark.skipif(not kernels.enabled(), reason="numba kernels are off (UAVGYM_NUMBA=0 or no numba)")


@needs_kernels
def test_integrate_kernel_matches_the_numpy_integrator():
    from uavgym.integrators import integrate_zoh
    from uavgym.kernels import quadrotor_attitude as kernel

    rng = np.random.default_rng(0)
    n = 500
    x = np.concatenate([rng.uniform(-1.1, 1.1, (n, 3)), rng.uniform(-20, 20, (n, 3))], axis=1)
    u = rng.uniform(-0.8, 0.8, (n, 3))
    J = plant.AttitudeParams().J * rng.uniform(0.8, 1.2, (n, 3))
    dist = np.stack([rng.uniform(0, 0.6, (n, 3)), rng.uniform(0.3, 1.5, (n, 3)), rng.uniform(0, 6.3, (n, 3))], axis=1)
    t0 = rng.uniform(0, 20, n)
    for has_dist in (True, False):
        def f(xx, tau):
            w = dist[:, 0] * np.sin(dist[:, 1] * (t0 + tau)[:, None] + dist[:, 2]) if has_dist else np.zeros((n, 3))
            return plant.derivatives(xx, u, w, J)

        expected = integrate_zoh(f, x, 0.01, 2)
        out = np.empty_like(x)
        kernel.integrate_zoh(x, u, J, dist, has_dist, t0, 0.01, 2, out)
        np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-12)


def _run(scenario, use_kernel, reward=None, steps=200, seed=3):
    env = gym.make(ENV_ID, scenario=scenario, reward=reward).unwrapped
    env.batch.use_kernel = use_kernel
    out = [env.reset(seed=seed)]
    for a in actions(1, steps, seed=seed, push=False)[:, 0]:
        obs, r, te, tr, info = env.step(a)
        out.append((obs, dict(info, reward=r, terminated=te, truncated=tr)))
        if te or tr:
            out.append(env.reset())
    return out


@needs_kernels
@pytest.mark.parametrize("perturbation", [None, "step-disturbance", "fast-disturbance"])
def test_step_kernel_matches_the_numpy_model(perturbation):
    """One period of the compiled step against the documented model (plants.quadrotor_attitude, numpy) under
    the integrator, the saturation and the envelope, from random states and commands."""
    from uavgym.effects.saturation import saturate, saturated
    from uavgym.envs.quadrotor_attitude import QuadrotorAttitudeBatch
    from uavgym.integrators import integrate_zoh
    from uavgym.perturbations import perturb

    scenario = get_scenario("randomized") if perturbation is None else perturb(get_scenario("randomized"), perturbation)
    n = 400
    batch = QuadrotorAttitudeBatch(scenario, n, TrackingReward())
    batch.reset([np.random.default_rng(i) for i in range(n)], range(n))
    rng = np.random.default_rng(1)
    batch.x = np.concatenate([rng.uniform(-1.3, 1.3, (n, 3)), rng.uniform(-35, 35, (n, 3))], axis=1)
    batch.step_count[:] = rng.integers(0, 1500, n)
    batch.t = batch.step_count * batch.dt
    command = rng.uniform(-1.2, 1.2, (n, 3))
    x0, t0, J = batch.x.copy(), batch.t.copy(), batch.J.copy()
    limit = scenario.plant.torque_limit
    applied = saturate(command, limit)
    expected = integrate_zoh(lambda x, tau: plant.derivatives(x, applied, batch.disturbance.value(t0 + tau), J), x0,
                             batch.dt, batch.substeps)
    tilt = (np.abs(expected[:, :2]) > plant.MAX_TILT).any(axis=1)
    fast = (np.abs(expected[:, 3:]) > plant.MAX_RATE).any(axis=1)
    _, code, _, info = batch.step(command)
    np.testing.assert_allclose(batch.x, expected, rtol=1e-12, atol=1e-12)
    assert code.tolist() == np.where(tilt, 2, np.where(fast, 3, 0)).tolist()
    assert info["saturated"].tolist() == saturated(command, limit).tolist()
    np.testing.assert_allclose(info["disturbance"], batch.disturbance.value(batch.t), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(batch.current_observation(), batch.observation(batch.measurement()), rtol=1e-6)


@needs_kernels
@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
@pytest.mark.parametrize("shape", ["rational", "exponential"])
def test_compiled_step_matches_its_python_source(scenario, shape):
    reward = TrackingReward(error_shape=shape)
    compiled, numpy_path = _run(scenario, True, reward), _run(scenario, False, reward)
    assert len(compiled) == len(numpy_path)
    for (o1, i1), (o2, i2) in zip(compiled, numpy_path):
        np.testing.assert_allclose(o1, o2, rtol=1e-6, atol=1e-6)
        assert i1.keys() == i2.keys()
        for key in i1:
            if isinstance(i1[key], str):
                assert i1[key] == i2[key]
            else:
                np.testing.assert_allclose(i1[key], i2[key], rtol=1e-12, atol=1e-12, err_msg=key)


@needs_kernels
def test_compiled_step_matches_its_python_source_when_the_state_diverges():
    params = plant.AttitudeParams(torque_limit=1e300)
    for use_kernel in (True, False):
        env = gym.make(ENV_ID, scenario="nominal", params=params).unwrapped
        env.batch.use_kernel = use_kernel
        env.reset(seed=0)
        for _ in range(3):
            obs, reward, terminated, _, info = env.step(np.ones(3, np.float32))
            if terminated:
                break
        assert terminated and "non-finite" in info["termination"] and reward == -1.0
        assert np.all(np.isfinite(obs))


@pytest.mark.parametrize("scenario", ["paper", "paper-step", "nominal"])
def test_fixed_start_shortcut_sets_what_the_per_copy_draws_set(scenario):
    from uavgym.envs.quadrotor_attitude import QuadrotorAttitudeBatch

    fast = QuadrotorAttitudeBatch(get_scenario(scenario), 5, TrackingReward())
    slow = QuadrotorAttitudeBatch(get_scenario(scenario), 5, TrackingReward())
    slow._draws_nothing = False  # the per-copy loop
    rows = np.array([0, 2, 3])
    rngs = [np.random.default_rng(i) for i in rows]
    states = [r.bit_generator.state for r in rngs]
    fast.reset(rngs, rows)
    slow.reset([np.random.default_rng(i) for i in rows], rows)
    assert [r.bit_generator.state for r in rngs] == states and fast._draws_nothing  # nothing drawn
    for name in ("x", "J", "t", "step_count", "last_input", "first"):
        assert getattr(fast, name).tobytes() == getattr(slow, name).tobytes(), name
    if fast.disturbance is not None:
        assert fast.disturbance.params.tobytes() == slow.disturbance.params.tobytes()
    randomized = QuadrotorAttitudeBatch(get_scenario("randomized"), 2, TrackingReward())
    randomized.reset([np.random.default_rng(0), np.random.default_rng(1)], [0, 1])
    assert randomized._draws_nothing is False


# ---------------------------------------------------------------- other plants inherit the pattern

TRAJECTORY_ID = "uavgym/QuadrotorTrajectory-v0"


@pytest.mark.parametrize("env_id", [TRAJECTORY_ID, "uavgym/QuadrotorTrajectory-Residual-v0"])
@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_trajectory_vector_env_matches_sync_vector_env(env_id, mode):
    from uavgym.scenarios.quadrotor_trajectory import get_scenario as trajectory_scenario

    short = dataclasses.replace(
        trajectory_scenario("randomized"), name="short-randomized", duration=0.1, steady_state_from=0.0
    )
    assert _compare_with_sync(env_id, mode, steps=45, scenario=short) >= 2


SHORT_RANDOMIZED = {
    "uavgym/QuadrotorDelay-v0": "uavgym.scenarios.quadrotor_delay",
    "uavgym/SlungLoad-v0": "uavgym.scenarios.slung_load",
    "uavgym/FixedWingAttitude-v0": "uavgym.scenarios.fixed_wing_attitude",
}
"""Plain env id -> its scenarios module; the test runs its `randomized` scenario cut to 0.2 s, so that the
45 steps cross at least two autoresets."""


@pytest.mark.parametrize("env_id", [i for base in SHORT_RANDOMIZED for i in (base, base.replace("-v0", "-Residual-v0"))])
@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_vector_env_matches_sync_vector_env_on_the_other_plants(env_id, mode):
    import importlib

    scenarios = importlib.import_module(SHORT_RANDOMIZED[env_id.replace("-Residual-v0", "-v0")])
    short = dataclasses.replace(scenarios.get_scenario("randomized"), name="short-randomized", duration=0.2)
    assert _compare_with_sync(env_id, mode, steps=45, scenario=short) >= 2
