"""The bounded reward: no episode pays for ending early, on every env id and every built-in scenario."""

from __future__ import annotations

import importlib

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401
from baselines import make_controller
from uavgym.rewards import TrackingReward
from uavgym.rollout import rollout

PLAIN_IDS = sorted(k for k in gym.registry if k.startswith("uavgym/") and "-Residual-" not in k)


def _scenarios(env_id: str) -> list[str]:
    module = gym.spec(env_id).entry_point.split(":")[0].replace(".envs.", ".scenarios.")
    return list(importlib.import_module(module).SCENARIOS)


CASES = [(env_id, name) for env_id in PLAIN_IDS for name in _scenarios(env_id)]


def test_alive_reward_is_in_zero_one_and_the_ending_step_is_not_positive():
    rng = np.random.default_rng(0)
    w = TrackingReward(error_scale=(0.01, 0.02, 0.5), effort=0.3, saturation=0.7, termination_penalty=2.0)
    err = rng.normal(size=(1000, 3)) * rng.choice([1e-4, 1e-2, 1.0, 1e3], size=(1000, 1))
    err[:5] = np.array([np.nan, np.inf, -np.inf, 0.0, 1e300])[:, None]
    effort = rng.uniform(0.0, 5.0, 1000)  # clipped to [0, 1]
    sat = rng.random((1000, 4)) < 0.5
    alive = w(err, effort, sat, np.zeros(1000, dtype=np.int64))
    assert np.all(np.isfinite(alive)) and alive.min() >= 0.0 and alive.max() <= 1.0
    assert alive[3] == pytest.approx(1.0 - (0.3 * min(effort[3], 1.0) + 0.7 * sat[3].mean()) / 2.0)
    ended = w(err, effort, sat, np.ones(1000, dtype=np.int64))
    np.testing.assert_array_equal(ended, -2.0)


def test_error_scale_per_axis_gives_half_cost_at_the_scale():
    w = TrackingReward(error_scale=(0.001, 0.1), coarse_factor=10.0)
    fine = np.array([0.5, 1 / 3, 0.0])
    coarse = np.array([0.01 / 1.01, 0.005 / 1.005, 0.0])  # q / k^2
    np.testing.assert_allclose(w.error_cost(np.array([[0.001, 0.1], [0.001, 0.0], [0.0, 0.0]])), (fine + coarse) / 2)
    # far outside the fine scale the coarse term still has a slope
    far = w.error_cost(np.array([[0.01, 0.0], [0.02, 0.0]]))
    assert far[1] - far[0] > 0.05
    exp = TrackingReward(error_scale=0.1, error_shape="exponential", coarse_factor=1.0)
    np.testing.assert_allclose(exp.error_cost(np.array([[0.1]])), [1 - np.exp(-1)])
    with pytest.raises(ValueError, match="entries"):
        w.error_cost(np.zeros((2, 3)))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(error_scale=0.0), "error_scale"),
        (dict(error_scale=(0.1, -1.0)), "error_scale"),
        (dict(error_scale=()), "error_scale"),
        (dict(error_scale="x"), "error_scale"),
        (dict(termination_penalty=-1.0), "termination_penalty"),
        (dict(coarse_factor=0.0), "coarse_factor"),
        (dict(effort=float("nan")), "effort"),
        (dict(error_shape="log"), "error_shape"),
    ],
)
def test_bad_reward_weights_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TrackingReward(**kwargs)


def _crash_return(env: gym.Env, steps: int) -> tuple[float, int | None]:
    """Full input on every channel: the return and the step at which the episode terminated (or None)."""
    env.reset(seed=0)
    total = 0.0
    for k in range(steps):
        _, r, terminated, truncated, _ = env.step(np.ones(env.action_space.shape, np.float32))
        total += r
        if terminated:
            return total, k + 1
        if truncated:
            break
    return total, None


@pytest.mark.parametrize("env_id, scenario", CASES)
def test_ending_early_earns_less_than_the_expert_flying_the_whole_episode(env_id, scenario):
    env = gym.make(env_id, scenario=scenario)
    base = env.unwrapped
    expert_run = rollout(env, make_controller(env_id, "paper", base.control_spec), seed=0)
    assert expert_run["termination"] is None
    # the env declares the metric its comparisons are about, and the expert's value of it is finite
    assert np.isfinite(base.episode_metrics(expert_run)[base.headline_metric])
    expert_return = float(np.sum(expert_run["reward"]))
    assert np.all(expert_run["reward"] >= 0.0) and np.all(expert_run["reward"] <= 1.0)
    # an episode that ends within its first 20 steps earns at most 20 (reward <= 1 per step) minus the penalty
    assert expert_return > 20.0
    crash, k = _crash_return(env, 20_000)
    if k is not None:  # where full input crashes the vehicle, its return is below the expert's
        assert crash < expert_return
        assert crash <= k - base.batch.reward_weights.termination_penalty
    # the residual env with a zero correction is the expert: the same return
    residual = gym.make(env_id.replace("-v0", "-Residual-v0"), scenario=scenario)
    residual.reset(seed=0)
    total, done = 0.0, False
    while not done:
        _, r, terminated, truncated, _ = residual.step(np.zeros(residual.action_space.shape, np.float32))
        total, done = total + r, terminated or truncated
    assert total == pytest.approx(expert_return, rel=1e-9)


@pytest.mark.parametrize("shape", ["rational", "exponential"])
@pytest.mark.parametrize("scale", [0.01, (0.01, 0.2, 3.0)])
def test_the_compiled_reward_matches_the_numpy_specification(shape, scale):
    rng = np.random.default_rng(1)
    w = TrackingReward(error_scale=scale, effort=0.2, saturation=0.3, termination_penalty=0.5, error_shape=shape,
                       coarse_factor=7.0)
    err = rng.normal(size=(500, 3)) * rng.choice([1e-4, 1e-2, 1.0, 1e3], size=(500, 1))
    err[:3] = np.array([np.nan, np.inf, 0.0])[:, None]
    effort = rng.uniform(-0.5, 2.0, 500)
    effort[3] = np.nan
    sat = rng.random((500, 4)) < 0.3
    code = (rng.random(500) < 0.1).astype(np.int64)
    np.testing.assert_allclose(w(err, effort, sat, code), w.numpy_reward(err, effort, sat, code), rtol=0, atol=1e-12)


@pytest.mark.parametrize("shape", ["rational", "exponential"])
def test_the_reward_of_the_applied_inputs_is_the_reward_of_their_effort(shape):
    """TrackingReward.of_inputs (what every plant batch calls) = __call__ with E = mean(((u - trim) / half)^2)."""
    rng = np.random.default_rng(3)
    n = 200
    error, applied = rng.normal(0, 0.1, (n, 4)), rng.uniform(-2, 12, (n, 4))
    applied[0, 1] = np.nan
    trim, half = np.array([4.0, 5.0, 5.0, 6.0]), np.full(4, 5.0)
    saturated, code = rng.uniform(size=(n, 4)) < 0.2, np.where(rng.uniform(size=n) < 0.1, 2, 0)
    weights = TrackingReward(error_scale=(0.1, 0.2, 0.3, 0.05), error_shape=shape)
    normalized = (applied - trim) / half
    expected = weights.numpy_reward(error, (normalized * normalized).sum(axis=1) / 4, saturated, code)
    np.testing.assert_allclose(weights.of_inputs(error, applied, trim, half, saturated, code), expected, rtol=1e-12, atol=1e-15)
