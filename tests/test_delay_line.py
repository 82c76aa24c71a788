"""The delay line (uavgym.effects.delay): exact at the control period, per-copy reset, clear errors; and the
delays of uavgym/QuadrotorDelay-v0 as the env applies them."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401
from uavgym.effects.delay import DelayLine, TimeDelay, TimeDelayState, delay_steps
from uavgym.effects.protocol import Effect
from uavgym.scenarios.quadrotor_delay import SCENARIOS

ENV_ID = "uavgym/QuadrotorDelay-v0"


def through(line, x, t=None):
    """One period of a line: feed ``x``, read the value, advance (what the plant batch does)."""
    line.feed(x)
    out = line.value(t)
    line.advance()
    return out


def test_a_line_of_d_steps_returns_the_input_d_steps_later_exactly():
    rng = np.random.default_rng(0)
    steps = np.array([[0, 1], [2, 3], [7, 0]])
    line = DelayLine(3, 2, steps)
    assert isinstance(line, Effect)
    history = np.array([[1.5, -2.0], [0.25, 4.0], [9.0, 8.0]])
    line.reset((), [0, 1, 2], history)
    fed = rng.standard_normal((40, 3, 2)) * 1e3
    for k, x in enumerate(fed):
        line.feed(x)
        out = line.value(np.full(3, 0.01 * k))
        np.testing.assert_array_equal(line.value(None, np.array([2, 0])), out[[2, 0]])  # the rows' values alone
        line.advance()
        for i in range(3):
            for c in range(2):
                d = steps[i, c]
                expected = fed[k - d, i, c] if k >= d else history[i, c]
                assert out[i, c] == expected  # bit for bit, not approximately


def test_reset_of_one_copy_leaves_the_others_alone():
    line = DelayLine(2, 1, 3)
    xs = np.arange(1.0, 21.0)
    outs = []
    for k, v in enumerate(xs):
        if k == 10:
            line.reset((), [1], -7.0)
        outs.append(through(line, np.array([[v], [v]]))[:, 0])
    outs = np.array(outs)
    np.testing.assert_array_equal(outs[3:, 0], xs[:-3])  # copy 0 never restarted
    np.testing.assert_array_equal(outs[10:13, 1], [-7.0, -7.0, -7.0])  # copy 1: its new history first
    np.testing.assert_array_equal(outs[13:, 1], xs[10:-3])


def test_set_steps_beyond_capacity_raises():
    line = DelayLine(2, 1, 2, capacity=4)
    line.set_steps([0], np.array([[4]]))
    with pytest.raises(ValueError, match=r"\[0, 4\]"):
        line.set_steps([1], np.array([[5]]))
    with pytest.raises(ValueError, match=">= 0"):
        DelayLine(1, 1, -1)


def test_delay_steps_accepts_multiples_and_refuses_the_rest():
    np.testing.assert_array_equal(delay_steps([0.0, 0.07, 0.15, 0.25], 0.01), [0, 7, 15, 25])
    assert delay_steps(0.025, 0.0025) == 10
    with pytest.raises(ValueError, match="not a whole multiple"):
        delay_steps(0.025, 0.01)
    with pytest.raises(ValueError, match="not a whole multiple"):
        delay_steps(0.07 + 1e-6, 0.01)
    with pytest.raises(ValueError, match=">= 0"):
        delay_steps(-0.01, 0.01)
    with pytest.raises(ValueError, match="finite"):
        delay_steps(float("nan"), 0.01)
    with pytest.raises(ValueError, match="control period"):
        delay_steps(0.1, 0.0)


def test_time_delay_validation_and_told_delays():
    with pytest.raises(ValueError, match="input"):
        TimeDelay(input=-0.05)
    with pytest.raises(ValueError, match="model_output"):
        TimeDelay(model_output=(-0.1,))
    with pytest.raises(ValueError, match="scale"):
        TimeDelay(scale=(1.2, 0.8))
    spec = TimeDelay(input=0.15, model_input=0.1)
    np.testing.assert_array_equal(spec.steps(0.01, 2)[0], [15, 15])
    np.testing.assert_array_equal(spec.told_steps(0.01, 2)[0], [10, 10])
    with pytest.raises(ValueError, match="2 numbers"):
        TimeDelay(input=(0.1, 0.1, 0.1)).steps(0.01, 2)


def test_random_delay_scale_draws_whole_periods_inside_the_range():
    spec = TimeDelay(input=0.15, scale=(0.8, 1.2))
    state = TimeDelayState(spec, 50, 0.01, 4, (0, 1, 2, 0, 1, 2, 3, 3))
    rngs = [np.random.default_rng(i) for i in range(50)]
    state.reset(rngs, list(range(50)), np.zeros(4), np.zeros(8))
    d = state.input_steps
    assert d.dtype.kind == "i" and np.all((d >= 12) & (d <= 18))
    assert np.all(d == d[:, :1])  # one factor per copy, all channels alike
    assert len(np.unique(d[:, 0])) >= 4  # really drawn


# ---------------------------------------------------------------- through the env


def _run(scenario, steps, seed=0):
    env = gym.make(ENV_ID, scenario=scenario)
    env.reset(seed=seed)
    rng = np.random.default_rng(5)
    infos, meas = [], [env.unwrapped.measurement]
    for _ in range(steps):
        _, _, _, _, info = env.step(rng.uniform(-0.05, 0.05, env.action_space.shape).astype(np.float32))
        infos.append(info)
        meas.append(env.unwrapped.measurement)
    return env, infos, meas


def test_env_input_delay_is_exact():
    sc = dataclasses.replace(SCENARIOS["siso"], load=None)  # h = 100 ms = 10 periods
    _, infos, _ = _run(sc, 40)
    applied = np.array([i["applied_input"] for i in infos])
    acting = np.array([i["delayed_input"] for i in infos])
    np.testing.assert_array_equal(acting[10:], applied[:-10])
    np.testing.assert_array_equal(acting[:10], 0.0)  # at rest before t = 0
    assert np.max(np.abs(applied)) > 0


def test_env_measurement_delay_is_exact_per_axis():
    sc = SCENARIOS["flight"]  # height measured 250 ms = 100 periods late, angles on time
    _, infos, meas = _run(sc, 130)
    states = np.array([i["state"] for i in infos])
    y = np.array([m.y[0] for m in meas[1:]])
    np.testing.assert_array_equal(y[:, :6], states[:, :6])  # no delay on the attitude
    np.testing.assert_array_equal(y[100:, 6:], states[:-100, 6:])  # height and climb rate: 100 steps late
    np.testing.assert_array_equal(y[:100, 6:], 0.0)  # x(0) = 0 held before


def test_non_representable_delay_is_refused_by_the_scenario():
    with pytest.raises(ValueError, match="not a whole multiple"):
        dataclasses.replace(SCENARIOS["siso"], delay=TimeDelay(input=0.025))
    with pytest.raises(ValueError, match="not a whole multiple"):
        dataclasses.replace(SCENARIOS["siso"], delay=TimeDelay(input=0.1, model_input=0.105))
    with pytest.raises(ValueError, match=">= 0"):
        dataclasses.replace(SCENARIOS["siso"], delay=TimeDelay(input=-0.1))


def test_delay_mismatch_tells_the_controller_h_model():
    sc = dataclasses.replace(SCENARIOS["siso"], delay=TimeDelay(input=0.15, model_input=0.1))
    env = gym.make(ENV_ID, scenario=sc)
    env.reset(seed=0)
    assert env.unwrapped.control_spec.model.input_delay == (0.1,)
    np.testing.assert_array_equal(env.unwrapped.batch.delay.input_steps, [[15]])
