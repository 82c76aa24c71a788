"""Batched evaluation: ``rollout_batch`` records on a native vector env exactly what ``rollout`` records one
seed at a time on the single env, and ``evaluate`` (which runs all seeds at once) gives the one-by-one loop's numbers, on every
plant, with every expert, and when copies end at different steps."""

import dataclasses
import importlib

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401
from baselines import EXPERTS
from baselines.quadrotor_attitude import FiniteTimeBackstepping
from uavgym.control import resolve
from uavgym.evaluation import EvaluationResult, evaluate
from uavgym.rollout import rollout, rollout_batch

SCENARIO_MODULES = {
    "uavgym/QuadrotorAttitude-v0": "uavgym.scenarios.quadrotor_attitude",
    "uavgym/QuadrotorTrajectory-v0": "uavgym.scenarios.quadrotor_trajectory",
    "uavgym/QuadrotorDelay-v0": "uavgym.scenarios.quadrotor_delay",
    "uavgym/SlungLoad-v0": "uavgym.scenarios.slung_load",
    "uavgym/FixedWingAttitude-v0": "uavgym.scenarios.fixed_wing_attitude",
}
SEEDS = [5, 6, 7]


def short_randomized(env_id, duration=1.0):
    module = importlib.import_module(SCENARIO_MODULES[env_id])
    return dataclasses.replace(module.get_scenario("randomized"), name="short-randomized", duration=duration,
                               steady_state_from=duration / 2)


def loop(env_id, factory, scenario, seeds):
    """Today's one-by-one evaluation: one single env, one episode per seed."""
    env = gym.make(env_id, scenario=scenario)
    controller = factory(env.unwrapped.control_spec, 1)
    runs = [rollout(env, controller, seed=s) for s in seeds]
    return runs, [env.unwrapped.episode_metrics(r) for r in runs]


def assert_same_records(a, b):
    assert sorted(a) == sorted(b)
    for key in a:
        if isinstance(a[key], np.ndarray):
            assert a[key].dtype == b[key].dtype and a[key].shape == b[key].shape, key
            assert a[key].tobytes() == b[key].tobytes(), key
        else:
            assert a[key] == b[key], key


@pytest.mark.parametrize("env_id", list(SCENARIO_MODULES))
def test_evaluate_gives_the_one_by_one_loops_numbers(env_id):
    sc = short_randomized(env_id)
    experts = {name: resolve(target) for name, target in EXPERTS[env_id].items()}
    result = evaluate(env_id, experts, scenario=sc, seeds=SEEDS, keep_trajectories=True)
    for name, factory in experts.items():
        runs, metrics = loop(env_id, factory, sc, SEEDS)
        for i, (run, values) in enumerate(zip(runs, metrics)):
            assert_same_records(run, result.trajectories[name][i])
            for metric, value in values.items():
                np.testing.assert_array_equal(result.values[name][metric][i], value, err_msg=f"{name} {metric}")
    assert set(result.values) == set(experts) and result.seeds == SEEDS


class TipsSomeOver:
    """The paper's expert, except that copies which start with roll above 0.1 rad get full positive roll
    torque (on top, so the command saturates): they tip over at different steps, the others fly on."""

    def __init__(self, spec, num_envs=1):
        self.inner = FiniteTimeBackstepping(spec, num_envs)
        self.push = np.zeros(num_envs, dtype=bool)
        self.limit = spec.input_high[0]

    @property
    def disturbance_estimate(self):
        return self.inner.disturbance_estimate

    def reset(self, seed=None, mask=None):
        self.inner.reset(seed=seed, mask=mask)

    def act(self, m):
        self.push[m.first] = m.y[m.first, 0] > 0.1
        u = np.array(self.inner.act(m))
        u[self.push, 0] += 4.0 * self.limit
        return u


def test_copies_that_end_early_are_recorded_to_their_end_only():
    env_id = "uavgym/QuadrotorAttitude-v0"
    sc = short_randomized(env_id, duration=2.0)
    seeds = list(range(20, 28))
    envs = gym.make_vec(env_id, num_envs=len(seeds), vectorization_mode="vector_entry_point",
                        autoreset_mode="Disabled", scenario=sc)
    batch = rollout_batch(envs, [TipsSomeOver(envs.control_spec, len(seeds))], [seeds])[0]
    runs, _ = loop(env_id, TipsSomeOver, sc, seeds)
    steps = [r["steps"] for r in runs]
    assert min(steps) < max(steps) == sc.num_steps and len(set(steps)) >= 3  # several different ends
    assert {r["termination"] for r in runs} >= {None, "attitude beyond |phi|, |theta| <= 1.2 rad"}
    for run, record in zip(runs, batch):
        assert_same_records(run, record)
        assert record["time"].shape == (record["steps"] + 1,) and record["reward"].shape == (record["steps"],)


def test_rollout_batch_refuses_what_does_not_fit_the_env():
    env_id = "uavgym/QuadrotorAttitude-v0"
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", autoreset_mode="Disabled")
    expert = FiniteTimeBackstepping(envs.control_spec, 2)
    with pytest.raises(ValueError, match=r"3 seed\(s\) need 3 copies, the env has 2"):
        rollout_batch(envs, [expert], [[1, 2, 3]])
    with pytest.raises(ValueError, match=r"one list of seeds per controller: 1 controller\(s\), 2 list\(s\)"):
        rollout_batch(envs, [expert], [[1], [2]])
    with pytest.raises(ValueError, match="FiniteTimeBackstepping has no attribute 'energy' to record"):
        rollout_batch(envs, [expert], [[1, 2]], record=[["energy"]])


def test_exact_inputs_skip_the_float32_action_space():
    env_id = "uavgym/QuadrotorAttitude-v0"
    env = gym.make(env_id, scenario=short_randomized(env_id))
    spec = env.unwrapped.control_spec
    through_env = rollout(env, FiniteTimeBackstepping(spec, 1), seed=5)
    exact = rollout(env, FiniteTimeBackstepping(spec, 1), seed=5, exact_inputs=True)
    unsaturated = np.abs(exact["commanded_input"]) < spec.input_high
    np.testing.assert_array_equal(exact["applied_input"][unsaturated], exact["commanded_input"][unsaturated])
    assert not np.array_equal(through_env["applied_input"], exact["applied_input"])  # float32 rounds the input
    np.testing.assert_allclose(through_env["attitude"], exact["attitude"], rtol=0, atol=1e-6)


def test_markdown_puts_the_headline_metric_first():
    values = {c: {m: np.array([1.0, 2.0]) for m in ("m1", "m2", "m3")} for c in ("a", "b")}
    table = EvaluationResult("x", "paper", [0, 1], "a", values, headline_metric="m3").to_markdown().splitlines()
    assert [line for line in table if line.startswith("| controller")] == ["| controller | m3 | m1 | m2 |"] * 2
    assert table[4].startswith("| a | 1.5 ± 0.707 |")
    assert EvaluationResult("x", "paper", [0, 1], "a", values).to_markdown().splitlines()[2] == "| controller | m1 | m2 | m3 |"
    env_id = "uavgym/QuadrotorAttitude-v0"
    result = evaluate(env_id, {"paper": FiniteTimeBackstepping}, scenario=short_randomized(env_id), seeds=[1])
    headline = gym.make(env_id).unwrapped.headline_metric
    assert result.headline_metric == headline and result.to_markdown().splitlines()[2].startswith(f"| controller | {headline} |")
