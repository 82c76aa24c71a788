"""Held-out perturbations (uavgym.perturbations) on every plant: each changes what it says and nothing the
controllers are told; measurement noise (the scenarios' ``measurement_noise``) has the stated spread, is
seeded per copy (vector copy i == single env with seed s + i) and is not moved by a refused action."""

import dataclasses
import importlib
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401
from baselines import EXPERTS
from uavgym import perturbations as pert
from uavgym.control import resolve
from uavgym.effects.disturbances import FilteredWhiteNoiseState
from uavgym.evaluation import evaluate
from uavgym.plants.fixed_wing_attitude import FixedWingParams
from uavgym.plants.slung_load import SlungLoadParams
from uavgym.rollout import rollout

ROOT = Path(__file__).resolve().parents[1]

MODULES = {
    "uavgym/QuadrotorAttitude-v0": "uavgym.scenarios.quadrotor_attitude",
    "uavgym/QuadrotorTrajectory-v0": "uavgym.scenarios.quadrotor_trajectory",
    "uavgym/QuadrotorDelay-v0": "uavgym.scenarios.quadrotor_delay",
    "uavgym/SlungLoad-v0": "uavgym.scenarios.slung_load",
    "uavgym/FixedWingAttitude-v0": "uavgym.scenarios.fixed_wing_attitude",
}
IDS = list(MODULES)
PAPER = {i: "paper-hover" if "Delay" in i else "paper" for i in IDS}
"""Each env's deterministic paper scenario."""


def scenario(env_id, name, **changes):
    return dataclasses.replace(importlib.import_module(MODULES[env_id]).get_scenario(name), **changes)


def short(env_id, name, duration=1.0, **changes):
    """``name`` cut to ``duration`` seconds (steady-state window from half of it)."""
    return scenario(env_id, name, duration=duration, steady_state_from=duration / 2, **changes)


def make_vec(env_id, sc, num_envs=1, **kwargs):
    return gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", scenario=sc, **kwargs)


def batch_after_reset(env_id, sc, num_envs=1, seed=0):
    envs = make_vec(env_id, sc, num_envs)
    envs.reset(seed=seed)
    return envs.batch


# ---------------------------------------------------------------- the registry


def test_registry_names_and_bad_names():
    assert pert.PERTURBATIONS == ("mass+30", "mass-30", "step-disturbance", "fast-disturbance", "sensor-noise")
    base = scenario(IDS[0], "randomized")
    with pytest.raises(ValueError, match="unknown perturbation 'mass\\+50'; valid: mass\\+30, mass-30, "
                                         "step-disturbance, fast-disturbance, sensor-noise"):
        pert.perturb(base, "mass+50")
    with pytest.raises(TypeError, match="has no perturbations"):
        pert.perturb(pert.STEP_TIME, "mass+30")


@pytest.mark.parametrize("env_id", IDS)
def test_every_perturbation_applies_on_top_of_every_scenario(env_id):
    module = importlib.import_module(MODULES[env_id])
    for base in module.SCENARIOS.values():
        for name in pert.PERTURBATIONS:
            if name == "fast-disturbance" and base.name in ("nominal", "paper-nominal"):
                with pytest.raises(ValueError, match=f"scenario '{base.name}' has none"):
                    pert.perturb(base, name)
                continue
            sc = pert.perturb(base, name)
            assert type(sc) is type(base) and sc.name == f"{base.name}/{name}"
            assert dataclasses.replace(sc, name=base.name, description=base.description) != base


# ---------------------------------------------------------------- mass +- 30 %: the plant changes, the model does not


@pytest.mark.parametrize("name, factor", [("mass+30", 1.3), ("mass-30", 0.7)])
def test_mass_changes_the_plant_and_not_the_controllers_model(name, factor):
    rel = dict(rel=1e-12)

    def both(env_id, base):
        return (batch_after_reset(env_id, base, 3, seed=4),
                batch_after_reset(env_id, pert.perturb(base, name), 3, seed=4))

    # attitude: the plant's inertia (this plant has no mass), on paper and on top of randomized (same seed)
    env_id = IDS[0]
    nominal, perturbed = both(env_id, scenario(env_id, "paper"))
    assert perturbed.J == pytest.approx(factor * perturbed.params.J[None, :].repeat(3, 0), **rel)
    assert perturbed.spec.model == nominal.params and nominal.J[0] == pytest.approx(nominal.params.J, **rel)
    nominal, perturbed = both(env_id, scenario(env_id, "randomized"))
    assert perturbed.J == pytest.approx(factor * nominal.J, **rel) and np.ptp(nominal.J[:, 0]) > 0

    # 6-DOF: mass and inertia
    env_id = IDS[1]
    for base in ("paper", "randomized"):
        nominal, perturbed = both(env_id, scenario(env_id, base))
        assert perturbed.mass == pytest.approx(factor * nominal.mass, **rel)
        assert perturbed.J == pytest.approx(factor * nominal.J, **rel)
        assert perturbed.spec.model.mass == nominal.params.mass and perturbed.spec.model.J == pytest.approx(nominal.params.J)

    # delay: every plant gain b / factor, i.e. inertias and mass x factor; the told model is nominal
    env_id = IDS[2]
    for base in ("paper-hover", "randomized"):
        nominal, perturbed = both(env_id, scenario(env_id, base))
        p = perturbed.params
        assert p.I / perturbed.gain_scale[:, :3] == pytest.approx(factor * p.I / nominal.gain_scale[:, :3], **rel)
        assert p.mass / perturbed.gain_scale[:, 3] == pytest.approx(factor * p.mass / nominal.gain_scale[:, 3], **rel)
        assert perturbed.spec.model == nominal.spec.model
    nominal, perturbed = both(env_id, scenario(env_id, "siso"))
    assert perturbed.gain_scale == pytest.approx(nominal.gain_scale / factor, **rel)

    # slung load: the quadrotor's and the payload's masses; the controllers keep the nominal plant
    env_id = IDS[3]
    for base in ("paper", "randomized"):
        nominal, perturbed = both(env_id, scenario(env_id, base))
        assert perturbed.params.quad_mass == pytest.approx(factor * SlungLoadParams().quad_mass, **rel)
        assert perturbed.load_mass == pytest.approx(factor * nominal.load_mass, **rel)
        assert perturbed.cable_length == pytest.approx(nominal.cable_length, **rel)
        assert perturbed.spec.model == SlungLoadParams() and perturbed.input_center == pytest.approx(nominal.input_center)

    # fixed wing: the simulated airframe's mass and inertia tensor, its engine kept; the model is nominal
    env_id = IDS[4]
    nominal, perturbed = both(env_id, scenario(env_id, "randomized"))
    p0 = FixedWingParams()
    assert perturbed.params.mass == pytest.approx(factor * p0.mass, **rel)
    assert perturbed.params.inertia == pytest.approx(tuple(factor * j for j in p0.inertia), **rel)
    assert perturbed.params.thrust_max == pytest.approx(p0.thrust_max, **rel)
    assert perturbed.spec.model.params == p0 and nominal.params == p0


def test_heavier_attitude_plant_accelerates_less_under_the_same_torque():
    env_id = IDS[0]
    base = scenario(env_id, "nominal", initial_attitude=(0.0, 0.0, 0.0))
    rates = []
    for sc in (base, pert.perturb(base, "mass+30")):
        env = gym.make(env_id, scenario=sc)
        env.reset(seed=0)
        _, _, _, _, info = env.step(np.array([0.5, -0.3, 0.2], dtype=np.float32))
        rates.append(info["rate"])
    # from rest, omega_dot = J^-1 tau: one period later the rate is 1/1.3 of the nominal (up to gyroscopic terms)
    assert rates[1] == pytest.approx(rates[0] / 1.3, rel=1e-3)


@pytest.mark.parametrize("env_id", IDS)
def test_mass_perturbation_changes_the_flight(env_id):
    base = short(env_id, PAPER[env_id], duration=0.3)
    finals = []
    for sc in (base, pert.perturb(base, "mass+30")):
        env = gym.make(env_id, scenario=sc)
        expert = resolve(EXPERTS[env_id]["paper"])(env.unwrapped.control_spec, 1)
        finals.append(rollout(env, expert, seed=1)["tracking_error"])
    assert np.max(np.abs(finals[1] - finals[0])) > 1e-6


# ---------------------------------------------------------------- step disturbance


STEP = {
    "uavgym/QuadrotorAttitude-v0": (0.25, 0.15, 0.2),
    "uavgym/QuadrotorTrajectory-v0": (0.5,) * 6,
    "uavgym/QuadrotorDelay-v0": (2 * 7.5e-3, 2 * 7.5e-3, 1.3e-2, 0.65),  # (2, 2, 1, 1) x (I_x, I_y, I_z, m) of OS4
    "uavgym/SlungLoad-v0": (0.25, 0.25, 0.15),
    "uavgym/FixedWingAttitude-v0": (0.2, 0.15, 0.3),
}
"""The documented step heights per plant (input or disturbance units)."""


@pytest.mark.parametrize("env_id", IDS)
def test_step_disturbance_adds_the_stated_step_at_40_percent(env_id):
    base = short(env_id, "randomized")
    records = []
    for sc in (base, pert.perturb(base, "step-disturbance")):
        env = gym.make(env_id, scenario=sc)
        expert = resolve(EXPERTS[env_id]["paper"])(env.unwrapped.control_spec, 1)
        records.append(rollout(env, expert, seed=7))
    t = records[0]["time"][: min(len(r["time"]) for r in records)]
    added = records[1]["disturbance"][: t.size] - records[0]["disturbance"][: t.size]
    assert t[-1] > 0.9
    np.testing.assert_allclose(added[t < 0.39], 0.0, atol=1e-9)
    np.testing.assert_allclose(added[t > 0.41], np.broadcast_to(STEP[env_id], added[t > 0.41].shape), rtol=1e-9, atol=1e-12)


# ---------------------------------------------------------------- fast disturbance


SINUSOIDAL = {
    "uavgym/QuadrotorAttitude-v0": lambda b, t: b.disturbance.value(t),
    "uavgym/QuadrotorTrajectory-v0": lambda b, t: b.disturbance.value(t),
    "uavgym/SlungLoad-v0": lambda b, t: b.disturbance(t),
    "uavgym/FixedWingAttitude-v0": lambda b, t: b.disturbance.value(t),
}
"""How to evaluate each sinusoidal plant's disturbance at times t (one per copy)."""


@pytest.mark.parametrize("env_id", list(SINUSOIDAL))
@pytest.mark.parametrize("base_name", ["paper", "randomized"])
def test_fast_disturbance_is_the_disturbance_2_5x_faster_and_1_5x_larger(env_id, base_name):
    base = scenario(env_id, base_name)
    nominal = batch_after_reset(env_id, base, 4, seed=9)
    fast = batch_after_reset(env_id, pert.perturb(base, "fast-disturbance"), 4, seed=9)
    d = SINUSOIDAL[env_id]
    for t in (np.array([0.3, 1.7, 4.1, 9.0]), np.array([12.5, 0.05, 7.7, 2.2])):
        np.testing.assert_allclose(d(fast, t), 1.5 * d(nominal, 2.5 * t), rtol=1e-10, atol=1e-12)
        assert np.max(np.abs(d(fast, t) - d(nominal, t))) > 0.05


def test_fast_disturbance_speeds_up_the_fixed_wing_attitude_gust_and_turbulence():
    env_id = IDS[4]
    base = scenario(env_id, "paper")
    nominal = batch_after_reset(env_id, base, 1)
    fast = batch_after_reset(env_id, pert.perturb(base, "fast-disturbance"), 1)
    t = np.linspace(4.0, 8.0, 41)
    gust = lambda b, s: np.concatenate([b.gust.value(np.array([v])) for v in s])  # noqa: E731
    np.testing.assert_allclose(gust(fast, t), 1.5 * gust(nominal, 5.0 + 2.5 * (t - 5.0)), atol=1e-9)
    turbulent = scenario(env_id, "turbulence-moderate")
    (s0, l0), (s1, l1) = turbulent.turbulence.scales(), pert.perturb(turbulent, "fast-disturbance").turbulence.scales()
    assert s1 == pytest.approx(1.5 * s0) and l1 == pytest.approx(l0 / 2.5)


def test_fast_disturbance_makes_the_delay_plants_gusts_faster_and_stronger():
    env_id = IDS[2]
    base = scenario(env_id, "paper-hover")
    dt = base.control_period
    stats = []
    for sc in (base, pert.perturb(base, "fast-disturbance")):
        gust = FilteredWhiteNoiseState(sc.gust, 200, dt)
        gust.reset([np.random.default_rng(i) for i in range(200)], range(200))
        values = []
        for k in range(400):
            values.append(gust.value(np.full(200, k * dt)))
            gust.advance()
        g = np.stack(values[100:])[..., 0]  # the roll gust, past the filter's start from rest
        lag1 = np.mean(g[1:] * g[:-1]) / np.mean(g * g)
        stats.append((np.std(g), lag1))
    sigma = base.gust.sigma[0]
    # the fast gust: 1.5x the standard deviation, and the filter's pole exp(-Ts / tau) with tau / 2.5
    assert stats[0][0] == pytest.approx(sigma, rel=0.06)
    assert stats[1][0] == pytest.approx(1.5 * sigma, rel=0.06)
    assert stats[0][1] == pytest.approx(np.exp(-dt / 0.2), abs=0.03)
    assert stats[1][1] == pytest.approx(np.exp(-dt * 2.5 / 0.2), abs=0.03)
    siso = scenario(env_id, "siso")
    assert pert.perturb(siso, "fast-disturbance").load.amplitude == pytest.approx((1.5 * siso.load.amplitude[0],))


# ---------------------------------------------------------------- sensor noise


@pytest.mark.parametrize("env_id", IDS)
def test_sensor_noise_has_the_stated_spread_and_reaches_the_observation(env_id):
    n, steps = 64, 40
    base = short(env_id, "randomized")
    if "FixedWing" in env_id:  # no output saturation: the measured attitude is chi1 + n + s exactly
        base = dataclasses.replace(base, output_limit=None)
    noisy_sc = pert.perturb(base, "sensor-noise")
    sigma = np.asarray(noisy_sc.measurement_noise)
    exact, noisy = make_vec(env_id, base, n, autoreset_mode="Disabled"), make_vec(env_id, noisy_sc, n, autoreset_mode="Disabled")
    exact.reset(seed=100)
    obs, _ = noisy.reset(seed=100)
    expert = resolve(EXPERTS[env_id]["paper"])(exact.control_spec, n)
    diffs = []
    for _ in range(steps):
        m_exact, m_noisy = exact.measurement, noisy.measurement
        diffs.append(m_noisy.y - m_exact.y)
        assert obs.tobytes() == noisy.batch.observation(m_noisy).tobytes()  # built from the noisy measurement
        assert not np.allclose(obs, exact.batch.observation(m_exact))
        a = np.clip(exact.control_spec.normalize(expert.act(m_exact)), -1, 1).astype(np.float32)
        exact.step(a)
        obs, *_ = noisy.step(a)
    d = np.stack(diffs).reshape(-1, sigma.size)
    assert d.std(axis=0) == pytest.approx(sigma, rel=0.06)
    assert np.all(np.abs(d.mean(axis=0)) < 4 * sigma / np.sqrt(d.shape[0]))
    assert abs(np.corrcoef(np.stack(diffs)[1:, :, 0].ravel(), np.stack(diffs)[:-1, :, 0].ravel())[0, 1]) < 0.05


def test_noise_figures_are_the_documented_sensor_figures():
    assert pert.ANGLE_NOISE == pytest.approx(np.deg2rad(0.1)) and pert.RATE_NOISE == pytest.approx(np.deg2rad(0.05))
    assert (pert.POSITION_NOISE, pert.VELOCITY_NOISE) == (0.01, 0.05)
    attitude = pert.perturb(scenario(IDS[0], "paper"), "sensor-noise").measurement_noise
    assert attitude == pytest.approx((np.deg2rad(0.1),) * 3 + (np.deg2rad(0.05),) * 3)
    delay = pert.perturb(scenario(IDS[2], "paper-hover"), "sensor-noise").measurement_noise
    assert delay == pytest.approx((np.deg2rad(0.1),) * 3 + (np.deg2rad(0.05),) * 3 + (0.01, 0.05))


@pytest.mark.parametrize("env_id", IDS)
def test_noisy_vector_copy_i_is_the_single_env_with_seed_s_plus_i(env_id):
    n, seed, steps = 3, 21, 45
    sc = pert.perturb(short(env_id, "randomized", duration=0.2), "sensor-noise")
    envs = make_vec(env_id, sc, n)
    singles = [gym.make(env_id, scenario=sc) for _ in range(n)]
    obs, _ = envs.reset(seed=seed)
    for i, env in enumerate(singles):
        assert env.reset(seed=seed + i)[0].tobytes() == obs[i].tobytes()
    rng = np.random.default_rng(0)
    pending = np.zeros(n, dtype=bool)
    resets = 0
    for _ in range(steps):
        a = rng.uniform(-0.3, 0.3, (n, *envs.single_action_space.shape)).astype(np.float32)
        obs, reward, terminated, truncated, _ = envs.step(a)
        y = envs.measurement.y
        for i, env in enumerate(singles):
            if pending[i]:
                o, r = env.reset()[0], 0.0
                resets += 1
            else:
                o, r, *_ = env.step(a[i])
            assert o.tobytes() == obs[i].tobytes() and r == reward[i]
            assert env.unwrapped.measurement.y[0].tobytes() == y[i].tobytes()
        pending = terminated | truncated
    assert resets >= n


@pytest.mark.parametrize("env_id", IDS)
def test_noise_is_seeded_and_a_refused_action_does_not_move_it(env_id):
    sc = pert.perturb(short(env_id, "randomized"), "sensor-noise")
    first = gym.make(env_id, scenario=sc)
    first.reset(seed=3)
    y0 = first.unwrapped.measurement.y.copy()
    same = gym.make(env_id, scenario=sc)
    same.reset(seed=3)
    assert same.unwrapped.measurement.y.tobytes() == y0.tobytes()
    other = gym.make(env_id, scenario=sc)
    other.reset(seed=4)
    exact = gym.make(env_id, scenario=dataclasses.replace(sc, measurement_noise=None))
    noise = []
    for seed, env in ((3, first), (4, other)):
        exact.reset(seed=seed)
        noise.append(env.unwrapped.measurement.y - exact.unwrapped.measurement.y)
    assert np.all(noise[0] != 0) and np.all(noise[0] != noise[1])
    bad = np.full(first.action_space.shape, 2.0, dtype=np.float32)
    with pytest.raises(ValueError, match=r"\[-1, 1\]"):
        first.step(bad)
    assert first.unwrapped.batch.measurement().y.tobytes() == y0.tobytes()
    good = np.zeros(first.action_space.shape, dtype=np.float32)
    assert first.step(good)[0].tobytes() == same.step(good)[0].tobytes()


def test_measurement_noise_is_checked():
    with pytest.raises(ValueError, match=r"one standard deviation per measured output \(phi, theta, psi, p, q, r\)"):
        scenario(IDS[0], "paper", measurement_noise=(0.1, 0.1))
    with pytest.raises(ValueError, match="measurement_noise must be finite and >= 0"):
        scenario(IDS[3], "paper", measurement_noise=(0.01,) * 9 + (-1.0,))


# ---------------------------------------------------------------- the evaluator


def test_evaluate_under_a_perturbation_is_paired_against_the_same_perturbed_seeds():
    env_id = IDS[0]
    sc = short(env_id, "randomized", duration=2.0)
    experts = {k: resolve(v) for k, v in EXPERTS[env_id].items() if k in ("paper", "pid")}
    plain = evaluate(env_id, experts, scenario=sc, seeds=[3, 4])
    heavy = evaluate(env_id, experts, scenario=sc, seeds=[3, 4], perturbation="mass+30")
    assert heavy.perturbation == "mass+30" and heavy.scenario == sc.name and plain.perturbation is None
    assert "perturbation `mass+30`" in heavy.to_markdown() and heavy.to_dict()["perturbation"] == "mass+30"
    assert not np.allclose(heavy.values["paper"]["ss_rms_rad"], plain.values["paper"]["ss_rms_rad"])
    with pytest.raises(ValueError, match="unknown perturbation"):
        evaluate(env_id, experts, scenario=sc, seeds=[3], perturbation="heavy")


def test_cli_perturbations_one_table_each_and_bad_names_in_one_line(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT)] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else [])))
    head = [sys.executable, "-m", "harness", "evaluate", "--env", "uavgym/SlungLoad-v0", "--controllers", "paper",
            "pid", "--seeds", "1"]
    cmd = head + ["--perturb", "mass+30", "step-disturbance", "--out", str(tmp_path)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("**uavgym/SlungLoad-v0**, scenario `paper`, perturbation `") == 2
    assert (tmp_path / "mass+30" / "evaluation.json").is_file() and (tmp_path / "step-disturbance" / "evaluation.md").is_file()
    bad = subprocess.run(head + ["--perturb", "windy"], capture_output=True, text=True, cwd=tmp_path, env=env,
                         timeout=300)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr == ("uavgym evaluate: error: unknown perturbation 'windy'; valid: mass+30, mass-30, "
                          "step-disturbance, fast-disturbance, sensor-noise\n")
