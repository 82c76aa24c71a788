"""The reproductions' runner: a batch of several controllers and seeds gives each copy the numbers it gets
alone, the env path gives rollout's numbers bit for bit, and execute runs identical groups once, in
parallel processes or here, with the same results."""

import dataclasses
import io

import gymnasium as gym
import numpy as np

import uavgym  # noqa: F401
from baselines.quadrotor_attitude import BacksteppingGains, CascadedPID, FiniteTimeBackstepping
from baselines.quadrotor_delay import OriginalUDE, PredictorUDE
from baselines.reproduction.runner import Plan, Task, execute, group, run_groups, simulate
from uavgym.rollout import rollout
from uavgym.scenarios.quadrotor_attitude import get_scenario as attitude_scenario
from uavgym.scenarios.quadrotor_delay import get_scenario as delay_scenario

ATTITUDE = "uavgym/QuadrotorAttitude-v0"
DELAY = "uavgym/QuadrotorDelay-v0"


def _delay(duration=1.0):
    """A short ``randomized`` delay scenario: every seed draws its own plant, delay and gusts."""
    return dataclasses.replace(delay_scenario("randomized"), duration=duration)


def test_a_shared_batch_gives_every_copy_its_own_numbers():
    sc = _delay()
    pair = simulate([group(DELAY, sc, PredictorUDE, seeds=(3, 4)), group(DELAY, sc, OriginalUDE, seeds=(5,))])
    alone = [simulate([group(DELAY, sc, PredictorUDE, seeds=(s,))])[0][0] for s in (3, 4)]
    ude = simulate([group(DELAY, sc, OriginalUDE, seeds=(5,))])[0][0]
    for got, want in zip(pair[0] + pair[1], alone + [ude]):
        for key in ("state", "tracking_error", "applied_input", "commanded_input", "saturated"):
            np.testing.assert_array_equal(got[key], want[key])
    assert not np.allclose(pair[0][0]["state"], pair[0][1]["state"])  # different seeds, different runs
    assert pair[0][0]["steps"] == sc.num_steps and pair[0][0]["termination"] is None


def test_env_float32_actions_reproduce_rollout_bit_for_bit():
    sc = dataclasses.replace(attitude_scenario("paper"), duration=1.0)
    env = gym.make(ATTITUDE, scenario=sc)
    want = rollout(env, FiniteTimeBackstepping(env.unwrapped.control_spec, 1), seed=0)
    got = simulate([group(ATTITUDE, sc, FiniteTimeBackstepping, record=("disturbance_estimate",), exact_inputs=False),
                    group(ATTITUDE, sc, CascadedPID, exact_inputs=False)])[0][0]
    for key in ("time", "attitude", "tracking_error", "applied_input", "commanded_input", "saturated", "estimate",
                "estimate_time"):
        np.testing.assert_array_equal(got[key], want[key], err_msg=key)


def test_arguments_equal_to_the_defaults_make_the_same_group():
    sc = attitude_scenario("paper")
    plain = group(ATTITUDE, sc, FiniteTimeBackstepping).key()
    assert group(ATTITUDE, sc, FiniteTimeBackstepping, gains=None).key() == plain
    assert group(ATTITUDE, sc, FiniteTimeBackstepping, gains=BacksteppingGains()).key() != plain


def test_execute_runs_identical_groups_once_and_processes_change_nothing():
    sc = _delay(duration=0.5)
    plans = {"a": Plan({"x": group(DELAY, sc, PredictorUDE), "y": group(DELAY, sc, OriginalUDE)}),
             "b": Plan({"same-as-x": group(DELAY, sc, PredictorUDE)}, {"t": Task(sum, ((1, 2),))})}
    log = io.StringIO()
    here = execute(plans, jobs=1, log=log)
    lines = log.getvalue().splitlines()
    assert len(lines) == 2  # one batch (both controllers of the scenario) and the task
    assert "2 controller run(s)" in "".join(lines)
    np.testing.assert_array_equal(here["a"]["x"][0]["state"], here["b"]["same-as-x"][0]["state"])
    assert here["b"]["t"] == 3
    pool = execute(plans, jobs=2, log=None)
    np.testing.assert_array_equal(pool["a"]["y"][0]["state"], here["a"]["y"][0]["state"])
    assert run_groups({"x": plans["a"].groups["x"]})["x"][0]["steps"] == sc.num_steps
