"""`uavgym reproduce 002`: dispatch, the bisection and stability criteria, and experiment (a)'s numbers."""

import json

import numpy as np
import pytest

from baselines.quadrotor_delay import OriginalUDE, PredictorUDE, reference_model_response
from baselines.reproduction import PAPERS
from baselines.reproduction import paper002 as rep


def test_paper_002_is_dispatched():
    assert PAPERS["002"][0] == "baselines.reproduction.paper002"


def test_bisection_finds_the_last_stable_period():
    calls = []

    def ok(n):
        calls.append(n)
        return n <= 37

    out = rep._bisect(ok, 0, 100, 0.01)
    assert out["margin_s"] == pytest.approx(0.37)
    assert len(calls) <= 9  # bisection, not a scan
    assert rep._bisect(lambda n: True, 0, 100, 0.01)["note"].startswith(">=")
    assert rep._bisect(lambda n: False, 0, 100, 0.01)["margin_s"] is None


def _fake(e, ended=-1):
    t = np.arange(len(e)) * 0.01
    e = np.asarray(e, float)[None, :, None]
    return {"time": t, "error": e, "ended": np.array([ended])}


def test_stability_criteria():
    t = np.arange(1001) * 0.01
    decaying = 0.05 * np.exp(-0.2 * t) * np.sin(5 * t)
    growing = 0.001 * np.exp(0.2 * t) * np.sin(5 * t)
    settled = 0.2 * np.exp(-3 * t)
    assert rep.stable(_fake(settled), 0.01) and rep.decaying(_fake(settled), 0.01)
    assert not rep.stable(_fake(decaying), 0.002) and rep.decaying(_fake(decaying), 0.002)
    assert not rep.decaying(_fake(growing), 0.001)
    assert not rep.stable(_fake(settled, ended=50), 0.01) and not rep.decaying(_fake(settled, ended=50), 0.01)


def test_experiment_a_numbers():
    sc = rep.siso(0.07)
    paper, ude = rep.simulate(sc, PredictorUDE), rep.simulate(sc, OriginalUDE)
    assert rep.stable(paper, 0.01) and not rep.stable(ude, 0.01)
    ym = reference_model_response(paper["reference"][0, :, 0], 5.0, 0.01, 7)
    before_load = paper["time"] < 5.0
    # measured 0.0012 rad: the delayed plant follows the reference model driven by r(t - h1)
    assert np.max(np.abs(paper["output"][0, before_load, 0] - ym[before_load])) < 0.005
    assert rep.iae(paper) < 0.5 * rep.iae(ude)


def test_simulate_seeds_run_as_one_batch_like_single_runs():
    import dataclasses

    sc = rep.siso(0.1, load=False, gust=dataclasses.replace(rep.SISO_GUST, t_on=0.0), duration=1.0)
    both = rep.simulate(sc, PredictorUDE, seeds=(3, 4))
    one = rep.simulate(sc, PredictorUDE, seeds=(4,))
    np.testing.assert_array_equal(both["output"][1], one["output"][0])
    assert not np.allclose(both["output"][0], both["output"][1])  # different wind


def test_json_report_is_plain_json():
    res = {"setup": {"a": np.float64(1.0)}, "claims": {"x": [{"pass": np.bool_(True)}]}, "runs": {"big": 1},
           "margin": {"paper": {"margin_s": float("inf")}}}
    text = json.dumps(rep.json_report(res))
    assert "runs" not in json.loads(text) and '"inf"' in text
