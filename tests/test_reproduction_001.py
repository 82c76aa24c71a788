"""`uavgym reproduce 001`: dispatch, the batch runner, the convergence/recovery metrics and the claims' logic."""

import dataclasses
import json

import numpy as np
import pytest

from baselines.fixed_wing import ObserverBackstepping, TraditionalBackstepping
from baselines.reproduction import PAPERS
from baselines.reproduction import paper001 as rep
from uavgym.scenarios.fixed_wing import get_scenario


def test_paper_001_is_dispatched():
    assert PAPERS["001"][0] == "baselines.reproduction.paper001"


def _fake_run(error_deg, ended=-1):
    e = np.deg2rad(np.asarray(error_deg, float))
    K = e.shape[0] - 1
    z = np.zeros((1, K, 3))
    return {"time": np.arange(K + 1) * 0.01, "error": e[None], "ended": np.array([ended]), "commanded": z + 100.0,
            "saturated": z.astype(bool), "output_saturated": z.astype(bool), "limit": np.full(3, 500.0)}


def test_convergence_and_recovery_times():
    sc = get_scenario("paper")  # gust 5-10 s, band 1 deg
    t = np.arange(2001) * 0.01
    e = np.zeros((2001, 3))
    e[:, 0] = np.where(t < 2.0, 3.0, 0.2)  # inside the band from 2 s
    e[(t >= 6.0) & (t < 11.5), 1] = 4.0  # knocked out by the gust, back 1.5 s after its end
    m = rep.tracking_metrics(_fake_run(e), sc)
    assert m["convergence_s"] == pytest.approx(2.0)
    assert m["recovery_after_gust_s"] == pytest.approx(1.5)
    assert m["peak_after_5s_deg"]["beta"] == pytest.approx(4.0)
    assert m["max_command_over_limit"] == pytest.approx(0.2)
    e[:, 2] = np.where(t < 4.9, 0.0, 2.0)  # leaves the band just before the gust: not converged by then
    assert rep.tracking_metrics(_fake_run(e), sc)["convergence_s"] == float("inf")
    assert rep.tracking_metrics(_fake_run(e, ended=10), sc)["terminated"]


def test_simulate_runs_seeds_as_one_batch_and_records_the_experts_estimates():
    sc = dataclasses.replace(get_scenario("randomized"), duration=0.5)
    both = rep.simulate(sc, ObserverBackstepping, seeds=(3, 4))
    one = rep.simulate(sc, ObserverBackstepping, seeds=(4,))
    np.testing.assert_allclose(both["chi1"][1], one["chi1"][0], rtol=0, atol=1e-12)
    assert not np.allclose(both["chi1"][0], both["chi1"][1])
    assert np.isfinite(both["chi1_hat"][:, :-1]).all() and np.isnan(both["chi1_hat"][:, -1]).all()
    # the estimate starts on the measurement, which is the truth plus the fault (zero at t = 0)
    np.testing.assert_allclose(both["chi1_hat"][:, 0], both["chi1"][:, 0], atol=1e-12)
    tb = rep.simulate(sc, TraditionalBackstepping)
    assert np.isnan(tb["chi1_hat"]).all()


def test_claims_follow_the_estimation_numbers():
    est = {"attitude_rms_deg": dict.fromkeys(rep.AXES, 0.1), "measurement_rms_deg": dict.fromkeys(rep.AXES, 0.5),
           "attitude_while_clipped_rms_deg": {"beta": 1.0}, "measurement_while_clipped_rms_deg": {"beta": 2.0},
           "fault_rms_deg": dict.fromkeys(rep.AXES, 0.5), "fault_error_rms_deg": dict.fromkeys(rep.AXES, 0.1),
           "d1_gust_rms": dict.fromkeys(rep.AXES, 0.05), "d1_gust_error_rms": dict.fromkeys(rep.AXES, 0.01),
           "d2_after_gust_rms": dict.fromkeys("pqr", 1.0), "d2_after_gust_error_rms": dict.fromkeys("pqr", 0.5)}
    good = {"convergence_s": 1.0, "recovery_after_gust_s": 1.0, "rmse_deg": dict.fromkeys(rep.AXES, 0.5),
            "input_limit_pct": 0.0, "max_command_over_limit": 0.5}
    bad = dict(good, convergence_s=float("inf"), rmse_deg=dict.fromkeys(rep.AXES, 2.0))
    windup = {"paper": dict(good, terminated=False, input_limit_pct=5.0),
              "paper-no-aux": dict(good, terminated=False, input_limit_pct=50.0)}
    res = {"estimation": {"paper": {"paper": est}, "paper-no-fault": {"paper": est}, "paper-tight-output": {"paper": est}},
           "tracking": {"paper": {"paper": good, "backstepping": bad}, "paper-250Nm": windup}}
    verdicts = [c["pass"] for c in rep._claims(res, "paper")]
    # d1 accurate, d2 not (0.5 > 0.3) twice, attitude, clipped, fault, inputs, convergence, vs backstepping
    # x2, anti-windup
    assert verdicts == [True, False, False, True, True, True, True, True, True, True, True]
    windup["paper"]["input_limit_pct"] = 49.0  # a tie (within 5 %) is no improvement
    assert rep._claims(res, "paper")[-1]["pass"] is False
    res["estimation"]["paper"] = {}
    assert [c["pass"] for c in rep._claims(res, "paper")] == [False]


def test_json_report_is_plain_json():
    res = {"runs": {"big": 1}, "tracking": {"paper": {"x": {"convergence_s": float("inf")}}}, "claims": {}}
    text = json.dumps(rep.json_report(res))
    assert "runs" not in json.loads(text) and '"inf"' in text
