"""The contract every registered env meets, checked over the product of env ids and their scenarios (one
place for it, made from :data:`uavgym.manifest.PLANTS`, so a new plant is covered by its manifest entry): gymnasium's and SB3's
``check_env``, bit-identical episodes for a seed, different draws for different seeds, clear errors for bad
actions that leave the env untouched, an unknown scenario named with the ones that exist, and an import of
the package that stays free of torch, SB3, matplotlib and numba."""

import importlib
import os
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import uavgym  # noqa: F401  (registers the ids)
from uavgym import manifest

PLANTS = {plant.env_id: importlib.import_module(plant.scenarios).SCENARIOS for plant in manifest.PLANTS}
"""Every plain env id -> its scenario table (from the manifest)."""

ROOT = Path(__file__).resolve().parents[1]

RESIDUAL = {env_id: env_id.replace("-v0", "-Residual-v0") for env_id in PLANTS}
EVERY_SCENARIO = [(env_id, name) for env_id, table in PLANTS.items() for name in sorted(table)]


def test_every_registered_uavgym_id_is_covered():
    registered = {env_id for env_id in gym.registry if env_id.startswith("uavgym/")}
    assert registered == set(PLANTS) | set(RESIDUAL.values())


def test_importing_uavgym_and_its_vector_envs_pulls_no_training_or_plotting_stack():
    code = (
        "import sys, uavgym, uavgym.vector\n"
        "heavy = [m for m in ('torch', 'stable_baselines3', 'matplotlib', 'numba') if m in sys.modules]\n"
        "print(','.join(heavy) or 'none')\n"
    )
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "none"


def _check(target: gym.Env) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(target, skip_render_check=True)
        sb3_check_env(target, warn=True)
    # expected: the unbounded observation Box; anything else the checkers say is a finding
    other = [str(w.message) for w in caught if "infinity" not in str(w.message)]
    assert other == []


@pytest.mark.parametrize("env_id, scenario", EVERY_SCENARIO)
def test_check_env_passes(env_id, scenario):
    _check(gym.make(env_id, scenario=scenario).unwrapped)


@pytest.mark.parametrize("env_id", list(PLANTS))
def test_check_env_passes_on_the_residual_id(env_id):
    env = gym.make(RESIDUAL[env_id]).unwrapped  # the residual env itself, not the plain env inside
    assert env.spec.id == RESIDUAL[env_id]
    _check(env)


def test_no_time_limit_is_registered():
    # every env truncates itself at its scenario's duration, so longer custom scenarios are not cut short
    for env_id in list(PLANTS) + list(RESIDUAL.values()):
        assert gym.spec(env_id).max_episode_steps is None, env_id


def _episode(env_id: str, scenario: str, seed: int, steps: int = 40) -> list[tuple]:
    env = gym.make(env_id, scenario=scenario)
    env.action_space.seed(123)
    obs, info = env.reset(seed=seed)
    record = [(obs, 0.0, False, False, info)]
    for _ in range(steps):
        out = env.step(0.3 * env.action_space.sample())
        record.append(out)
        if out[2] or out[3]:
            break
    return record


@pytest.mark.parametrize("env_id, scenario", EVERY_SCENARIO)
def test_same_seed_is_bit_identical(env_id, scenario):
    a, b = _episode(env_id, scenario, 7), _episode(env_id, scenario, 7)
    assert len(a) == len(b)
    for (o1, r1, te1, tr1, i1), (o2, r2, te2, tr2, i2) in zip(a, b):
        assert o1.dtype == np.float32 and o1.tobytes() == o2.tobytes()
        assert r1 == r2 and te1 == te2 and tr1 == tr2
        assert i1.keys() == i2.keys()
        for k in i1:
            np.testing.assert_array_equal(i1[k], i2[k], err_msg=k)


@pytest.mark.parametrize("env_id", list(PLANTS))
def test_different_seeds_draw_different_randomized_episodes(env_id):
    a, b = _episode(env_id, "randomized", 7, steps=5), _episode(env_id, "randomized", 8, steps=5)
    assert any(x[0].tobytes() != y[0].tobytes() for x, y in zip(a, b))


def _bad_actions(n: int) -> list[tuple]:
    zero = np.zeros(n)
    nan, inf, big = zero.copy(), zero.copy(), zero.copy()
    nan[0], inf[-1], big[n // 2] = np.nan, -np.inf, 1.5
    return [
        (np.zeros(n - 1, np.float32), ValueError, "shape"),
        (np.zeros((1, n), np.float32), ValueError, "shape"),
        (nan, ValueError, "finite"),
        (inf, ValueError, "finite"),
        (big, ValueError, r"\[-1, 1\]"),
        ("a" * n, TypeError, "numeric"),
        (np.array(["a"] * n), TypeError, "numeric"),
        (np.array([None] * n, dtype=object), TypeError, "numeric"),
    ]


@pytest.mark.parametrize("env_id", list(PLANTS))
def test_bad_actions_raise_and_leave_the_env_alone(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    n = env.action_space.shape[0]
    for action, error, match in _bad_actions(n):
        with pytest.raises(error, match=match):
            env.step(action)
    # the rejected actions did not advance the env: the next step matches a fresh env's first step
    good = np.linspace(-0.2, 0.2, n).astype(np.float32)
    obs, reward, *_ = env.step(good)
    fresh = gym.make(env_id)
    fresh.reset(seed=0)
    obs2, reward2, *_ = fresh.step(good)
    assert obs.tobytes() == obs2.tobytes() and reward == reward2


@pytest.mark.parametrize("env_id", list(PLANTS))
def test_unknown_scenario_lists_the_names(env_id):
    with pytest.raises(KeyError) as err:
        gym.make(env_id, scenario="no-such-scenario")
    assert "no-such-scenario" in str(err.value)
    for name in PLANTS[env_id]:
        assert name in str(err.value)
