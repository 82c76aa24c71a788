"""The contract every model-based controller in :data:`baselines.EXPERTS` meets, for every plant: it is
batch-first (copy i of an N-copy controller is the single controller on copy i's measurements), and a copy
restarts, alone, when ``reset(mask=...)`` names it or when its measurement says ``first``
(:class:`uavgym.control.Restarts`). Every ``"module:Class"`` string naming a controller (the experts, the
residual ids' experts) names the module that defines it."""

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401  (registers the ids)
from baselines import EXPERTS, make_controller
from uavgym.control import Measurement, resolve

EVERY_CONTROLLER = [(env_id, name) for env_id, table in EXPERTS.items() for name in table]
RESTART_AT = 12
STEPS = 25


def _closed_loop_measurements(env_id: str) -> tuple:
    """STEPS measurements of the default scenario flown by the paper's expert (with a small dither)."""
    env = gym.make(env_id)
    spec = env.unwrapped.control_spec
    expert = make_controller(env_id, "paper", spec)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    out = []
    for _ in range(STEPS):
        m = env.unwrapped.measurement
        out.append(m)
        a = np.clip(spec.normalize(expert.act(m)[0]) + rng.uniform(-0.05, 0.05, env.action_space.shape), -1, 1)
        env.step(a.astype(np.float32))
    return spec, out


def _tile(m: Measurement, n: int, first: np.ndarray | None = None) -> Measurement:
    return Measurement(np.repeat(m.t, n), np.repeat(m.y, n, 0), np.repeat(m.reference, n, 0),
                       np.repeat(m.last_input, n, 0), np.repeat(m.first, n) if first is None else first)


def _restart_run(env_id: str, name: str, by: str) -> bool:
    """Run a 3-copy controller beside single ones and restart copy 1 at step RESTART_AT (``by`` = "mask" or
    "first"); return whether restarting changed that copy's output."""
    spec, ms = _closed_loop_measurements(env_id)
    triple = make_controller(env_id, name, spec, num_envs=3)
    running = make_controller(env_id, name, spec)  # never restarted
    restarted = make_controller(env_id, name, spec)  # starts at ms[RESTART_AT]
    differ = False
    for k, m in enumerate(ms):
        first = None
        if k == RESTART_AT:
            if by == "mask":
                triple.reset(mask=np.array([False, True, False]))
            else:
                first = np.array([False, True, False]) | m.first.repeat(3)
        u3, u_run = triple.act(_tile(m, 3, first)), running.act(m)[0]
        assert u3.shape == (3, spec.input_high.shape[0]) and np.all(np.isfinite(u3))
        np.testing.assert_array_equal(u3[0], u_run)
        np.testing.assert_array_equal(u3[2], u_run)
        if k >= RESTART_AT:
            m1 = m if k > RESTART_AT else Measurement(m.t, m.y, m.reference, m.last_input, np.ones(1, bool))
            u_new = restarted.act(m1)[0]
            np.testing.assert_array_equal(u3[1], u_new)
            differ |= not np.allclose(u_run, u_new, rtol=0, atol=1e-9)
        else:
            np.testing.assert_array_equal(u3[1], u_run)
    assert np.max(np.abs(u_run)) > 0  # the outputs are not trivially zero
    return differ


@pytest.mark.parametrize("env_id, name", EVERY_CONTROLLER)
def test_copies_match_the_single_controller_and_reset_mask_restarts_one(env_id, name):
    differ = _restart_run(env_id, name, by="mask")
    if name == "paper":  # every expert has observer/filter state, so a restart must be visible
        assert differ


@pytest.mark.parametrize("env_id, name", EVERY_CONTROLLER)
def test_first_flag_restarts_a_copy_like_reset(env_id, name):
    differ = _restart_run(env_id, name, by="first")
    if name == "paper":
        assert differ


RESIDUAL_EXPERTS = [spec.kwargs["expert"] for spec in gym.registry.values() if "expert" in spec.kwargs]


@pytest.mark.parametrize("target", [t for table in EXPERTS.values() for t in table.values()] + RESIDUAL_EXPERTS)
def test_every_module_class_string_names_the_module_that_defines_the_class(target):
    module, name = target.split(":")
    cls = resolve(target)
    assert isinstance(cls, type) and (cls.__module__, cls.__qualname__) == (module, name)


@pytest.mark.parametrize("env_id", ["uavgym/QuadrotorAttitude-v0", "uavgym/FixedWingAttitude-v0",
                                    "uavgym/QuadrotorDelay-v0", "uavgym/SlungLoad-v0", "uavgym/QuadrotorTrajectory-v0"])
def test_a_compiled_expert_refuses_a_measurement_of_other_copies_in_one_line(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    m = env.unwrapped.measurement
    two = Measurement(*(np.concatenate([a, a]) for a in (m.t, m.y, m.reference, m.last_input, m.first)))
    expert = make_controller(env_id, "paper", env.unwrapped.control_spec, 1)
    with pytest.raises(ValueError, match=r"was built for 1 copies; got a measurement with y \(2, ") as err:
        expert.act(two)
    assert "\n" not in str(err.value)
