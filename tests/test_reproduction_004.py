"""`uavgym reproduce 004`: dispatch, the batch runs against the env, the metric helpers, the plan, and the
anti-swing and observer numbers the claims rest on."""

import dataclasses
import json
import math

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401
from baselines.reproduction import PAPERS
from baselines.reproduction import paper004 as rep
from baselines.reproduction.runner import group, run_groups
from baselines.slung_load import CFOAntiSwing, ESOAntiSwing, SwingPID, WAAntiSwing
from uavgym.rollout import rollout
from uavgym.scenarios.slung_load import get_scenario

S = rep.Settings()


def _one(sc, cls, seeds=(0,), **kwargs):
    record = ("disturbance_estimate", "energy") if cls is not SwingPID else ()
    return run_groups({"x": group(rep.ENV_ID, sc, cls, seeds=seeds, record=record, **kwargs)})["x"]


def test_paper_004_is_dispatched():
    assert PAPERS["004"][0] == "baselines.reproduction.paper004"


@pytest.mark.parametrize("cls", [CFOAntiSwing, SwingPID])
def test_simulate_copies_are_single_env_episodes(cls):
    sc = dataclasses.replace(get_scenario("randomized"), duration=1.0)
    both = _one(sc, cls, seeds=(3, 4))
    env = gym.make("uavgym/SlungLoad-v0", scenario=sc)
    for i, seed in enumerate((3, 4)):
        # the physical command as it is, as the reproductions give it (float32 actions would round it by 1e-7 N)
        alone = rollout(env, cls(env.unwrapped.control_spec, 1), seed=seed, exact_inputs=True)
        for key in ("state", "applied_input", "commanded_input", "cable_tension"):
            np.testing.assert_array_equal(both[i][key], alone[key], err_msg=key)
    assert not np.allclose(both[0]["state"], both[1]["state"])


def test_simulate_cuts_a_terminated_copy():
    flip = dataclasses.replace(get_scenario("nominal"), initial_state=(0, 0, 0, 1.4, 0, 0, 0, 0, 6.0, 0), duration=1.0)
    tr = _one(flip, WAAntiSwing)[0]
    assert "lower hemisphere" in tr["termination"]
    assert len(tr["time"]) == len(tr["applied_input"]) + 1 < 101
    assert rep.run_metrics(flip, tr, S.fine_band)["diverged"] == 1.0


def test_estimation_metrics_on_a_known_error():
    t = np.arange(201) * 0.01
    d = np.zeros((201, 3))
    est = np.zeros((200, 3))
    est[:, 0] = 0.1 * np.exp(-t[:-1])  # an error that decays from 0.1 N
    tr = {"estimate_time": t[:-1], "estimate": est, "disturbance": d}
    out = rep.estimation_metrics(tr, 0.5, S)
    assert out["initial_peak_N"] == pytest.approx(0.1)
    assert out["max_error_N"] == pytest.approx(0.1)
    assert out["convergence_s"] == pytest.approx(0.7, abs=0.011)  # 0.1 e^-t < 0.05 from t = ln 2
    assert out["rms_N"] == pytest.approx(np.sqrt(np.mean(est[:, 0] ** 2) / 3))
    assert out["overshoot_pct"] == 0.0  # never crosses zero


def test_anti_swing_and_observer_numbers():
    sc = get_scenario("paper")
    paper, wa, pid = (rep.run_metrics(sc, _one(sc, c)[0], S.fine_band) for c in (CFOAntiSwing, WAAntiSwing, SwingPID))
    # measured: swing settling 3.7 / 18.2 / 6.2 s; swing overshoot 9.4 / 15.8 / 13.9 deg
    assert paper["swing_settling_s"] < 5.0 < 6.0 < pid["swing_settling_s"] < 10.0 < wa["swing_settling_s"]
    assert paper["swing_overshoot_deg"] < 11.0 < 13.0 < pid["swing_overshoot_deg"] < wa["swing_overshoot_deg"]
    initial = math.degrees(math.acos(math.cos(0.2) * math.cos(0.15)))
    assert paper["peak_swing_deg"] == pytest.approx(initial) and wa["peak_swing_deg"] > initial + 1.0
    eso = _one(sc, ESOAntiSwing, observer_start="zero")[0]
    cfo = _one(sc, CFOAntiSwing, observer_start="zero")[0]
    e_eso, e_cfo = rep.estimation_metrics(eso, 0.5, S), rep.estimation_metrics(cfo, 0.5, S)
    assert e_cfo["rms_late_N"] < 0.2 * e_eso["rms_late_N"]  # measured 0.0025 vs 0.026 N
    assert e_cfo["initial_peak_N"] < 0.6 < 4.0 < e_eso["initial_peak_N"]  # measured 0.54 vs 4.37 N


def test_grid_and_shipped_tuning_share_the_expert_run():
    groups = rep.plan(S).groups
    assert groups["grid:0.9:0.05"].key() == groups["paper:paper"].key() == groups[f"tuning:{rep.SHIPPED}"].key()
    assert not any(k.startswith(("grid", "track", "randomized:")) for k in rep.plan(S, tables=False).groups)


def test_json_report_is_plain_json():
    res = {"settings": S, "setup": {"a": np.float64(1.0)}, "claims": {"x": [{"pass": np.bool_(True)}]},
           "runs": {"big": 1}, "metrics": {"paper": {"swing_settling_s": float("inf")}},
           "grid": {(0.9, 0.05): {"steady_rms_m": 0.001}}}
    data = json.loads(json.dumps(rep.json_report(res)))
    assert "runs" not in data and data["metrics"]["paper"]["swing_settling_s"] == "inf"
    assert data["grid"] == [{"r": 0.9, "e_ref_m": 0.05, "steady_rms_m": 0.001}]
