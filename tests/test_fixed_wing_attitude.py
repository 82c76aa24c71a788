"""uavgym/FixedWingAttitude-v0 (paper 001): trim, the nominal model against the 6-DOF plant, effects, the
env (the contract every env meets is tests/test_env_contract.py) and the controllers."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401
from baselines import controller_names, make_controller
from baselines.fixed_wing_attitude import CascadedPID, ObserverBackstepping, TraditionalBackstepping
from uavgym.control import Controller
from uavgym.effects.faults import ErfSensorFault
from uavgym.plants import fixed_wing_attitude as fw
from uavgym.plants import fixed_wing_attitude_model as fm
from uavgym.references import ErfReference
from uavgym.scenarios.fixed_wing_attitude import SCENARIOS

ENV_ID = "uavgym/FixedWingAttitude-v0"
RESIDUAL_ID = "uavgym/FixedWingAttitude-Residual-v0"
SHORT = dataclasses.replace(SCENARIOS["paper"], name="short", duration=0.3)


# ---------------------------------------------------------------- plant and model


def test_trim_holds_at_the_documented_condition():
    p = fw.FixedWingParams()
    tr = fw.trim(p)
    assert np.rad2deg(tr.alpha) == pytest.approx(1.0, abs=0.05)  # documented: alpha ~ 1 deg at 100 m/s, 3000 m
    assert fw.isa_density(3000.0) == pytest.approx(0.9093, abs=2e-4)  # ISA
    xd = fw.derivatives(tr.state[None], tr.moment[None], np.zeros((1, 3)), np.zeros((1, 3)), p)
    np.testing.assert_allclose(xd[0, 3:12], 0.0, atol=1e-9)  # all accelerations and angle rates vanish
    np.testing.assert_allclose(xd[0, :3], [100.0, 0.0, 0.0], atol=1e-9)  # level flight north at 100 m/s
    assert fw.autothrottle(np.array([100.0]), p)[0] == pytest.approx(tr.thrust)
    assert tr.thrust == pytest.approx(fm.FixedWingModel.nominal(p, None).thrust)
    # off trim it does not hold: 1 deg more alpha pitches the nose down and climbs
    x = fw.state_from_wind_angles(tr.alpha + np.deg2rad(1.0), 0.0, 0.0, 100.0, 3000.0)
    xd = fw.derivatives(x, tr.moment[None], np.zeros((1, 3)), np.zeros((1, 3)), p)
    assert xd[0, 10] < -0.1 and xd[0, 5] < -1.0


def test_nominal_model_agrees_with_the_6dof_plant_on_random_states():
    p = fw.FixedWingParams()
    rng = np.random.default_rng(0)
    n = 300
    a, b, mu = rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n), rng.uniform(-1.0, 1.0, n)
    gamma, V = rng.uniform(-0.4, 0.4, n), rng.uniform(60.0, 140.0, n)
    x = np.concatenate([fw.state_from_wind_angles(a[i], b[i], mu[i], V[i], rng.uniform(0, 6000), gamma[i])
                        for i in range(n)])
    x[:, 9:12] = rng.uniform(-1.0, 1.0, (n, 3))
    moment, thrust = rng.uniform(-400, 400, (n, 3)), rng.uniform(0, 400, n)
    still = np.zeros((n, 3))
    # the states really have the drawn wind-axis angles
    air = fw.air_data(x, still)
    np.testing.assert_allclose(np.stack([air.alpha, air.beta, air.mu, air.gamma, air.airspeed], 1),
                               np.stack([a, b, mu, gamma, V], 1), atol=1e-12)
    xd = fw.derivatives(x, moment, still, still, p, thrust=thrust)
    h = 1e-6
    plant_rate = (fw.attitude(x + h * xd, still) - fw.attitude(x - h * xd, still)) / (2 * h)
    chi1, chi2 = np.stack([a, b, mu], 1), x[:, 9:12]
    model_rate = fm.f1(chi1, V, air.density, thrust, gamma, p) + np.einsum("nij,nj->ni", fm.g1(chi1), chi2)
    assert np.max(np.abs(plant_rate)) > 0.5
    np.testing.assert_allclose(model_rate, plant_rate, atol=1e-7)
    model2 = fm.f2(chi1, chi2, V, air.density, p) + moment @ fm.g2(p).T
    np.testing.assert_allclose(model2, xd[:, 9:12], rtol=0, atol=1e-10)
    np.testing.assert_allclose(fm.g2(p), np.linalg.inv(p.J), atol=1e-15)
    # the chain-rule rates of the wind angles (the truth's chi1_dot) are the central difference, in a gust that
    # changes too
    gust, gust_rate = rng.normal(0.0, 5.0, (n, 3)), rng.normal(0.0, 3.0, (n, 3))
    xg = fw.derivatives(x, moment, gust, still, p, thrust=thrust)
    numeric = (fw.attitude(x + h * xg, gust + h * gust_rate) - fw.attitude(x - h * xg, gust - h * gust_rate)) / (2 * h)
    va, alpha, beta, ca, sa, cb, sb = fw.relative_wind(*x[:, 3:6].T, *gust.T)
    # the cosines and sines of the air data are those of its angles (computed as ratios, no trigonometric call)
    np.testing.assert_allclose(np.stack([ca, sa, cb, sb]), [np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)],
                               rtol=0, atol=1e-15)
    relative, relative_rate = x[:, 3:6] - gust, xg[:, 3:6] - gust_rate
    phi, theta = x[:, 6], x[:, 7]
    chain = np.stack(fw.wind_angle_rates(*relative.T, *relative_rate.T, va, ca, sa, cb, sb, np.sin(phi), np.cos(phi),
                                         np.sin(theta), np.cos(theta), xg[:, 6], xg[:, 7]), 1)
    assert np.max(np.abs(chain)) > 0.5
    np.testing.assert_allclose(chain, numeric, rtol=0, atol=1e-8)


def test_gusts_enter_through_the_air_relative_velocity():
    p = fw.FixedWingParams()
    x = fw.trim(p).state[None]
    head = np.array([[0.0, 0.0, 10.0]])  # a 10 m/s gust along body w: alpha drops by atan(10/100)
    a0, a1 = fw.air_data(x, np.zeros((1, 3))), fw.air_data(x, head)
    assert a0.alpha[0] - a1.alpha[0] == pytest.approx(np.arctan2(10, 100), rel=0.02)
    side = fw.air_data(x, np.array([[0.0, 20.0, 0.0]]))
    assert side.beta[0] == pytest.approx(-np.arcsin(20 / np.sqrt(100**2 + 20**2)), rel=0.01)


def test_bad_params_raise():
    with pytest.raises(ValueError, match="mass"):
        fw.FixedWingParams(mass=0.0)
    with pytest.raises(ValueError, match="positive definite"):
        fw.FixedWingParams(inertia=(1.0, 1.0, 1.0, 2.0))
    with pytest.raises(ValueError, match="moment_limit"):
        fw.FixedWingParams(moment_limit=(500.0, -1.0, 500.0))
    with pytest.raises(ValueError, match="output_limit"):
        dataclasses.replace(SCENARIOS["paper"], output_limit=(0.1, 0.0, 0.1))
    with pytest.raises(ValueError, match="rate"):
        ErfReference(amplitude=(1.0,), rate=(0.0,))
    with pytest.raises(ValueError, match="rate"):
        ErfSensorFault(amplitude=(0.01, 0.01), rate=(0.3, -0.5))
    with pytest.raises(ValueError, match="fault"):
        dataclasses.replace(SCENARIOS["paper"], fault=ErfSensorFault(amplitude=(0.01,), rate=(0.3,)))


# ---------------------------------------------------------------- env


def make(**kwargs):
    return gym.make(ENV_ID, **kwargs)


def test_scenarios_spaces_and_reference():
    assert sorted(SCENARIOS) == sorted(["paper", "paper-no-fault", "turbulence-light", "turbulence-moderate",
                                        "turbulence-severe", "randomized"])
    env = make()
    assert env.unwrapped.scenario.name == "paper"
    assert env.action_space.shape == (3,) and env.observation_space.shape == (18,)
    np.testing.assert_allclose(env.unwrapped.control_spec.input_high, 500.0)
    ref = SCENARIOS["paper"].reference(np.array([0.0, 2.0, 50.0]))
    np.testing.assert_allclose(np.rad2deg(ref[2, 0]), [1.0, 10.0, 15.0], atol=1e-9)
    np.testing.assert_allclose(ref[0, 0], 0.0)
    h = 1e-5  # derivatives of the erf reference
    num = (SCENARIOS["paper"].reference(np.array([2.0 + h])) - SCENARIOS["paper"].reference(np.array([2.0 - h]))) / (2 * h)
    np.testing.assert_allclose(num[0, 0], ref[1, 1], rtol=1e-7)
    np.testing.assert_allclose(num[0, 1], ref[1, 2], rtol=1e-6)
    _, info = env.reset(seed=0)
    np.testing.assert_allclose(np.rad2deg(info["chi1"]), [2.0, 0.0, 0.0], atol=1e-9)
    assert info["airspeed"] == pytest.approx(100.0)


def test_observation_holds_the_faulty_saturated_measurement_not_the_truth():
    # output limits of 0.86 deg on alpha (it trims at 1 deg) so that the saturation is exercised too
    env = make(scenario=dataclasses.replace(SCENARIOS["paper"], output_limit=(0.015, 0.2, 0.3)))
    obs, info = env.reset(seed=0)
    base = env.unwrapped
    spec = base.control_spec
    trim = spec.normalize(base.batch.input_rest).astype(np.float32)
    faults_active = clipped = 0
    for k in range(900):  # through the first 4 s of the gust at 5 s
        obs, _, te, _, info = env.step(trim)
        assert not te
        m = base.measurement
        np.testing.assert_allclose(obs[:3], m.y[0, :3] / 0.3, rtol=1e-6)  # observation = measurement
        expected = np.clip(info["chi1"] + info["fault"], -np.asarray(base.scenario.output_limit),
                           np.asarray(base.scenario.output_limit))
        np.testing.assert_allclose(m.y[0, :3], expected, atol=1e-12)
        if np.any(np.abs(info["fault"]) > 0):
            faults_active += 1
            assert np.all(m.y[0, :3] != info["chi1"])  # never the truth while a fault is active
            assert not np.allclose(obs[:3], info["chi1"] / 0.3, atol=0, rtol=0)
        clipped += int(info["output_saturated"][0])
    assert faults_active == 900
    assert clipped > 100  # the alpha reading was clipped


def test_disturbances_in_info():
    env = make()
    env.reset(seed=0)
    trim = env.unwrapped.control_spec.normalize(env.unwrapped.batch.input_rest).astype(np.float32)
    for _ in range(750):
        _, _, _, _, info = env.step(trim)
    # t = 7.5 s: the 1-cosine gust at its peak, d2 as printed, fault 0.5 erf(k t) deg
    np.testing.assert_allclose(info["gust"], [30.0, 20.0, 10.0], atol=1e-9)
    t = 7.5
    d2 = [0.2 * np.sin(0.1 * t) - 0.2 * np.cos(0.4 * t), 0.1 * np.sin(0.2 * t) - 0.2 * np.cos(0.5 * t),
          0.3 * np.sin(0.3 * t) - 0.3 * np.cos(0.5 * t)]
    np.testing.assert_allclose(info["disturbance"], d2, atol=1e-12)
    from scipy.special import erf
    np.testing.assert_allclose(np.rad2deg(info["fault"]), 0.5 * erf(np.array([0.3, 0.5, 0.4]) * t), atol=1e-12)
    assert np.max(np.abs(info["d1"])) > 0.05  # the gust shows up as a lumped d1 (rad/s)


def test_divergence_terminates_with_a_reason_and_finite_observation():
    env = make(scenario="paper-no-fault")
    env.reset(seed=0)
    for k in range(400):
        obs, r, te, tr, info = env.step(np.array([0.0, 1.0, 0.0], np.float32))  # full nose-up moment
        assert np.all(np.isfinite(obs))
        if te:
            break
    assert te and r == -1.0
    assert "alpha" in info["termination"] or "rate" in info["termination"]


# ---------------------------------------------------------------- controllers


def _run(cls, scenario, steps=None):
    env = make(scenario=scenario)
    env.reset(seed=0)
    ctrl = cls(env.unwrapped.control_spec, 1)
    spec = env.unwrapped.control_spec
    errs, est = [], []
    n = env.unwrapped.scenario.num_steps if steps is None else steps
    for _ in range(n):
        u = ctrl.act(env.unwrapped.measurement)[0]
        _, _, te, _, info = env.step(np.clip(spec.normalize(u), -1, 1).astype(np.float32))
        assert not te
        errs.append(info["tracking_error"])
        if hasattr(ctrl, "attitude_estimate"):
            est.append(ctrl.attitude_estimate[0] - info["chi1"])
    return np.rad2deg(np.array(errs)), np.rad2deg(np.array(est))


def test_registry_names_the_four_controllers():
    assert controller_names(ENV_ID) == ["paper", "paper-k1", "backstepping", "pid"]
    assert make_controller(ENV_ID, "paper-k1", make().unwrapped.control_spec).kappa == 1.0
    spec = make().unwrapped.control_spec
    for name in controller_names(ENV_ID):
        assert isinstance(make_controller(ENV_ID, name, spec), Controller)
    with pytest.raises(TypeError, match="FixedWingModel"):
        ObserverBackstepping(gym.make("uavgym/QuadrotorAttitude-v0").unwrapped.control_spec)
    with pytest.raises(ValueError, match="fault_gain"):
        ObserverBackstepping(spec, 1, fault_gain=-1.0)


def test_expert_tracks_the_paper_scenario_and_beats_traditional_backstepping():
    sc = dataclasses.replace(SCENARIOS["paper"], duration=12.0)
    e, est = _run(ObserverBackstepping, sc)
    tb, _ = _run(TraditionalBackstepping, sc)
    rmse, rmse_tb = np.sqrt(np.mean(e**2, 0)), np.sqrt(np.mean(tb**2, 0))
    # measured: expert [0.48, 1.24, 1.00] deg, traditional [1.5, 5.5, 30] deg (its mu runs away through the gust)
    assert np.all(rmse < [0.7, 1.8, 1.5])
    assert rmse_tb[2] > 5 * rmse[2] and rmse_tb[1] > 2 * rmse[1]
    assert np.max(np.abs(e[400:500]), axis=0).max() < 0.6  # measured 0.35 deg from 4 s to the gust at 5 s
    # the state observer follows the attitude through the gust (measured 0.95 deg RMS over all axes)
    assert np.sqrt(np.mean(est**2)) < 1.4


def test_cascaded_pid_is_stable_and_expert_tracks_turbulence():
    calm = dataclasses.replace(SCENARIOS["paper-no-fault"], gust=None, duration=8.0)
    e, _ = _run(CascadedPID, calm)
    assert np.all(np.abs(e[-100:]) < 1.5)  # measured 1.06 deg over 7-8 s (the PI loops are slow)
    assert np.all(np.abs(e[-100:]) < np.abs(e[100:200]).max(axis=0) + 1e-9)  # and still converging
    e, _ = _run(ObserverBackstepping, dataclasses.replace(SCENARIOS["turbulence-moderate"], duration=8.0))
    assert np.all(np.sqrt(np.mean(e[300:] ** 2, 0)) < 1.0)


def test_residual_env_with_zero_action_is_the_expert():
    res = gym.make(RESIDUAL_ID)
    res.reset(seed=0)
    env = make()
    env.reset(seed=0)
    spec = env.unwrapped.control_spec
    expert = ObserverBackstepping(spec, 1)
    for _ in range(40):
        u = expert.act(env.unwrapped.measurement)[0]
        _, _, _, _, info = env.step(np.clip(spec.normalize(u), -1, 1).astype(np.float32))
        obs_r, _, _, _, info_r = res.step(np.zeros(3, np.float32))
        np.testing.assert_array_equal(info_r["applied_input"], info["applied_input"])
    np.testing.assert_array_equal(info_r["chi1"], info["chi1"])
    assert obs_r.shape == (21,)


# ---------------------------------------------------------------- the batch on the PlantBatch base


def test_the_batch_is_a_plant_batch_with_its_effects_in_draw_order_and_the_generic_vector_env():
    from uavgym.effects.protocol import Effect
    from uavgym.envs.batch import PlantBatch
    from uavgym.envs.fixed_wing_attitude import DEFAULT_REWARD, FixedWingAttitudeBatch
    from uavgym.perturbations import perturb
    from uavgym.vector.base import PlantVectorEnv

    sc = perturb(perturb(SCENARIOS["randomized"], "step-disturbance"), "sensor-noise")
    batch = FixedWingAttitudeBatch(sc, 3)
    assert isinstance(batch, PlantBatch) and batch.reward_weights is DEFAULT_REWARD and batch.noise is None
    assert batch.effects == (batch.gust, batch.turbulence, batch.disturbance, batch.fault, batch.sensor_noise)
    assert all(isinstance(e, Effect) for e in batch.effects) and len(batch.disturbance.parts) == 3  # 2 sines, step
    assert batch.params == sc.simulated_params() and batch.spec.model == sc.model()
    with pytest.raises(TypeError, match="FixedWingScenario"):
        FixedWingAttitudeBatch(SCENARIOS["paper"].plant, 1)
    with pytest.raises(TypeError, match="FixedWingParams"):
        dataclasses.replace(SCENARIOS["paper"], plant=None)
    envs = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(envs.unwrapped, PlantVectorEnv) and type(envs.unwrapped.batch) is FixedWingAttitudeBatch


def test_kept_rows_after_a_partial_reset_are_the_rows_observed_anew():
    """The truth and measurement the batch keeps from its last step, with the reset copies observed again,
    are bit for bit those of every copy observed anew."""
    noisy = dataclasses.replace(SCENARIOS["randomized"], measurement_noise=(1e-3,) * 6)
    envs = gym.make_vec(ENV_ID, num_envs=5, vectorization_mode="vector_entry_point", scenario=noisy)
    envs.reset(seed=4)
    batch, rng = envs.unwrapped.batch, np.random.default_rng(1)
    for k in range(12):
        envs.step(rng.uniform(-1, 1, (5, 3)).astype(np.float32))
        if k in (4, 5, 9):  # twice in a row, then once
            envs.reset(options={"reset_mask": np.array([k != 9, False, True, False, k == 5])})
        some = np.array([4, 0, 2])  # reset and kept copies, out of order
        kept, kept_y, kept_some = batch.truth(), batch.measurement().y, batch.truth(some)
        batch._observed_key = None  # forget the kept rows
        fresh, fresh_y = batch.truth(), batch.measurement().y
        assert kept_y.tobytes() == fresh_y.tobytes(), k
        for key in kept:
            assert kept[key].tobytes() == fresh[key].tobytes(), (k, key)
            assert kept_some[key].tobytes() == fresh[key][some].tobytes(), (k, key)


# ---------------------------------------------------------------- the compiled step

from uavgym import kernels  # noqa: E402

needs_kernels = pytest.mark.skipif(not kernels.enabled(), reason="numba kernels are off (UAVGYM_NUMBA=0 or no numba)")


def test_kernel_rk4_matches_the_integrator_over_the_numpy_derivatives():
    """The kernel's RK4 (compiled, or Python with kernels off) against uavgym.integrators over the plant's
    elementwise functions run by numpy on the whole batch, with every effect of the RK4 stages."""
    from uavgym.effects.disturbances import SinusoidalDisturbanceState, StepDisturbance, StepDisturbanceState
    from uavgym.effects.turbulence import DiscreteGustState
    from uavgym.integrators import integrate_zoh
    from uavgym.kernels import fixed_wing_attitude as kernel

    p = fw.FixedWingParams()
    rng = np.random.default_rng(1)
    n = 200
    x = np.concatenate([fw.state_from_wind_angles(a, b, m, rng.uniform(60, 140), 3000.0, rng.uniform(-0.3, 0.3))
                        for a, b, m in rng.uniform(-0.3, 0.3, (n, 3))])
    x[:, 9:12] = rng.uniform(-1, 1, (n, 3))
    u, held = rng.uniform(-500, 500, (n, 3)), rng.normal(0, 2, (n, 3))
    sc = SCENARIOS["randomized"]
    gust, sines = DiscreteGustState(sc.gust, n), [SinusoidalDisturbanceState(d, n) for d in sc.d2]
    step = StepDisturbanceState(StepDisturbance(amplitude=(0.3, -0.2, 0.1), time=(2.0, 7.0, 12.0)), n)
    rngs = [np.random.default_rng(i) for i in range(n)]
    for effect in (gust, *sines, step):
        effect.reset(rngs, range(n))
    t0 = rng.uniform(0, 15, n)
    t0[:3] = [2.0 - 0.005, 7.0 - 0.01, 12.0]  # steps that switch on inside a period and at its start

    def f(xx, tau):
        s = t0 + tau
        return fw.derivatives(xx, u, held + gust.value(s), sum(d.value(s) for d in sines) + step.value(s), p)

    expected = integrate_zoh(f, x, 0.01, 2)
    P, K, Ji = fw.aero_constants(p), fw.throttle_constants(p), fw.inverse_inertia(p)
    out, xd, work, w = x.copy(), np.empty_like(x), np.empty((5, 12)), np.empty((2, kernel.FORCING_SIZE))
    sine_params = np.stack([d.params for d in sines], 1)
    for i in range(n):  # the kernel's per-copy functions, called from Python
        forcing_args = (held[i], gust.params, sc.gust.duration, sine_params, step.params, step.time.astype(float), True)
        kernel.rk4(out[i], i, t0[i], 0.01, 2, work, w, forcing_args, (u, P, K, Ji))
        kernel.derivatives(x[i], np.concatenate([held[i], 1e-3 * u[i]]), xd[i], i, (u, P, K, Ji))
    np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(xd, fw.derivatives(x, u, held, u * 1e-3, p), rtol=1e-12, atol=1e-10)


_PYTHON_RUN = """
import pickle, sys
import numpy as np
sys.path.insert(0, {root!r})
from tests.test_fixed_wing_attitude import run_for_comparison
from uavgym import kernels
assert not kernels.enabled()
pickle.dump(run_for_comparison(), open({out!r}, "wb"))
"""

COMPARED_SCENARIOS = ("paper", "randomized", "turbulence-severe", "randomized/sensor-noise", "paper/step-disturbance")


def run_for_comparison(steps: int = 120) -> dict:
    """Observations and infos of a few seeded episodes of :data:`COMPARED_SCENARIOS` (a vector env of 3 copies)."""
    from uavgym.perturbations import perturb

    out = {}
    for name in COMPARED_SCENARIOS:
        base, _, perturbation = name.partition("/")
        sc = perturb(SCENARIOS[base], perturbation) if perturbation else SCENARIOS[base]
        envs = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", scenario=sc)
        obs, info = envs.reset(seed=2)
        rng = np.random.default_rng(0)
        record = [(obs, info, envs.unwrapped.measurement.y)]
        for _ in range(steps):
            obs, reward, terminated, truncated, info = envs.step(rng.uniform(-0.5, 0.5, (3, 3)).astype(np.float32))
            record.append((obs, dict(info, reward=reward), envs.unwrapped.measurement.y))
        out[name] = record
    return out


@needs_kernels
def test_compiled_step_matches_the_same_functions_run_by_python(tmp_path):
    """The whole step compiled against the same source run by Python (UAVGYM_NUMBA=0, a fresh process)."""
    import os
    import pathlib
    import pickle
    import subprocess
    import sys

    root = str(pathlib.Path(__file__).resolve().parents[1])
    target = str(tmp_path / "python.pkl")
    env = dict(os.environ, UAVGYM_NUMBA="0")
    subprocess.run([sys.executable, "-c", _PYTHON_RUN.format(root=root, out=target)], check=True, env=env, cwd=root)
    python_run = pickle.load(open(target, "rb"))
    compiled_run = run_for_comparison()
    for name in COMPARED_SCENARIOS:
        for (o1, i1, y1), (o2, i2, y2) in zip(compiled_run[name], python_run[name]):
            np.testing.assert_allclose(o1, o2, rtol=1e-6, atol=1e-6, err_msg=name)
            np.testing.assert_allclose(y1, y2, rtol=1e-9, atol=1e-9, err_msg=name)
            assert i1.keys() == i2.keys()
            for key in i1:
                if i1[key].dtype != object:
                    np.testing.assert_allclose(i1[key], i2[key], rtol=1e-9, atol=1e-9, err_msg=f"{name} {key}")


@needs_kernels
def test_threads_do_not_change_the_steps():
    runs = []
    for threads in (1, 2):
        envs = gym.make_vec(ENV_ID, num_envs=2100, vectorization_mode="vector_entry_point", threads=threads,
                            scenario="turbulence-severe")
        obs, _ = envs.reset(seed=5)
        rng = np.random.default_rng(0)
        steps = [obs]
        for _ in range(5):
            obs, reward, _, _, info = envs.step(rng.uniform(-1, 1, (2100, 3)).astype(np.float32))
            steps += [obs, reward, info["d1"], info["state"]]
        runs.append(steps)
    for a, b in zip(*runs):
        assert a.tobytes() == b.tobytes()
