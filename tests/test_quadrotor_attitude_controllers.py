"""The model-based controllers of ``uavgym/QuadrotorAttitude-v0`` in closed loop, and their batch protocol."""

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401  (registers the env ids)
from baselines import controller_names, make_controller
from uavgym import metrics
from uavgym.control import Controller, Measurement
from uavgym.rollout import rollout

ENV_ID = "uavgym/QuadrotorAttitude-v0"
PAPER_DISTURBANCE_AMPLITUDE = np.array([0.5, 0.3, 0.4])
STEADY_FROM = 5.0

_CACHE = {}


def run(scenario, name):
    """One seeded episode of controller ``name`` on ``scenario`` (cached: each costs ~1 s)."""
    key = (scenario, name)
    if key not in _CACHE:
        env = gym.make(ENV_ID, scenario=scenario)
        controller = make_controller(ENV_ID, name, env.unwrapped.control_spec)
        _CACHE[key] = rollout(env, controller, seed=0)
    return _CACHE[key]


def test_registry_names_the_three_controllers():
    assert controller_names(ENV_ID) == ["paper", "literature", "pid"]
    assert controller_names("uavgym/QuadrotorAttitude-Residual-v0") == ["paper", "literature", "pid"]
    spec = gym.make(ENV_ID).unwrapped.control_spec
    for name in controller_names(ENV_ID):
        assert isinstance(make_controller(ENV_ID, name, spec), Controller)
    with pytest.raises(KeyError, match="paper"):
        make_controller(ENV_ID, "nope", spec)


# ---------------------------------------------------------------- closed loop on "paper"


@pytest.mark.parametrize("name", ["paper", "literature", "pid"])
def test_full_episode_without_termination(name):
    r = run("paper", name)
    assert r["steps"] == 2000 and r["termination"] is None
    assert r["time"].shape == (2001,) and r["tracking_error"].shape == (2001, 3)
    assert r["applied_input"].shape == (2000, 3)
    assert np.all(np.abs(r["applied_input"]) <= 0.8 + 1e-12)


def test_paper_expert_settles_and_tracks():
    r = run("paper", "paper")
    t, e = r["time"], r["tracking_error"]
    # measured: settles at 0.26 s, steady-state RMS 0.0033 rad
    assert metrics.settling_time(t, e) < 1.0
    assert metrics.steady_state_rms(t, e, STEADY_FROM) < 0.01
    # and it really started outside the band (the test is not trivially passed)
    assert np.max(np.abs(e[0])) > 0.05


def test_paper_expert_overshoots_less_than_literature():
    # measured roll overshoot with the reference amplitude as scale: 0.05 (paper) vs 0.69 (literature)
    paper = run("paper", "paper")
    lit = run("paper", "literature")
    os_paper = metrics.overshoot(paper["time"], paper["tracking_error"][:, 0], scale=0.2)
    os_lit = metrics.overshoot(lit["time"], lit["tracking_error"][:, 0], scale=0.2)
    assert os_paper < 0.2
    assert os_lit > 0.4
    assert os_paper < 0.5 * os_lit
    # the literature method, without virtual-control saturation, settles later
    assert metrics.settling_time(paper["time"], paper["tracking_error"]) < metrics.settling_time(
        lit["time"], lit["tracking_error"]
    )


def test_pid_is_stable():
    r = run("paper", "pid")
    t, e = r["time"], r["tracking_error"]
    assert metrics.steady_state_rms(t, e, STEADY_FROM) < 0.02  # measured 0.0057
    assert np.all(np.abs(e) < 0.2)
    assert "estimate" not in r  # the PID has no disturbance observer


def test_disturbance_observer_tracks_the_paper_disturbance():
    r = run("paper", "paper")
    te = r["estimate_time"]
    assert te.shape == (2000,) and r["estimate"].shape == (2000, 3)
    np.testing.assert_allclose(te, r["time"][:-1], atol=1e-12)
    truth = r["disturbance"][:-1]  # the disturbance at the estimate's measurement instants
    err = metrics.estimation_error_rms(te, r["estimate"], truth, t_from=STEADY_FROM)
    # measured: [0.032, 0.007, 0.019] N m, i.e. 6 %, 2 %, 5 % of the amplitudes
    assert np.all(err < 0.15 * PAPER_DISTURBANCE_AMPLITUDE)
    # a zero estimate would have an RMS error of A / sqrt(2), far above that
    zero_err = metrics.estimation_error_rms(te, np.zeros_like(truth), truth, t_from=STEADY_FROM)
    assert np.all(zero_err > 0.5 * PAPER_DISTURBANCE_AMPLITUDE)


def test_disturbance_estimate_vanishes_without_disturbance():
    r = run("nominal", "paper")
    te, est = r["estimate_time"], r["estimate"]
    np.testing.assert_array_equal(r["disturbance"], 0.0)
    # measured: at most 5e-5 N m in the initial transient (forward-Euler model error), 1e-7 after 5 s
    assert np.max(np.abs(est)) < 1e-3
    assert np.max(np.abs(est[te >= STEADY_FROM])) < 1e-5


# ---------------------------------------------------------------- batch protocol


def _measurements(steps, scenario="paper"):
    """Measurements of a closed-loop run of the expert (N = 1), built by the env."""
    env = gym.make(ENV_ID, scenario=scenario)
    spec = env.unwrapped.control_spec
    c = make_controller(ENV_ID, "paper", spec)
    c.reset(seed=0)
    env.reset(seed=0)
    out = []
    for _ in range(steps):
        m = env.unwrapped.measurement
        out.append(m)
        u = c.act(m)[0]
        env.step(np.clip(spec.normalize(u), -1, 1).astype(np.float32))
    return spec, out


def test_copies_are_independent():
    # different measurements per row: each row equals its own N = 1 controller's output
    spec, ms_a = _measurements(15, "paper")
    _, ms_b = _measurements(15, "paper-step")
    c_a = make_controller(ENV_ID, "paper", spec)
    c_b = make_controller(ENV_ID, "paper", spec)
    c2 = make_controller(ENV_ID, "paper", spec, num_envs=2)
    for ma, mb in zip(ms_a, ms_b):
        both = Measurement(
            t=np.concatenate([ma.t, mb.t]),
            y=np.concatenate([ma.y, mb.y]),
            reference=np.concatenate([ma.reference, mb.reference]),
            last_input=np.concatenate([ma.last_input, mb.last_input]),
            first=np.concatenate([ma.first, mb.first]),
        )
        u2 = c2.act(both)
        np.testing.assert_array_equal(u2[0], c_a.act(ma)[0])
        np.testing.assert_array_equal(u2[1], c_b.act(mb)[0])

