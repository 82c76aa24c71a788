"""`uavgym reproduce 001`: dispatch, the scenarios of the sensitivity probes, the settling/recovery metrics
and the claims' logic."""

import dataclasses
import json

import numpy as np
import pytest

from baselines.reproduction import PAPERS
from baselines.reproduction import paper001 as rep
from uavgym.scenarios.fixed_wing_attitude import get_scenario


def test_paper_001_is_dispatched():
    assert PAPERS["001"][0] == "baselines.reproduction.paper001"


def _fake_run(error_deg, terminated=False):
    e = np.deg2rad(np.asarray(error_deg, float))
    K = e.shape[0] - 1
    z = np.zeros((K, 3))
    return {"time": np.arange(K + 1) * 0.01, "tracking_error": e, "commanded_input": z + 100.0,
            "saturated": z.astype(bool), "output_saturated": z.astype(bool),
            "termination": "upset" if terminated else None}


def test_settling_and_recovery_times():
    sc = get_scenario("paper")  # gust 5-10 s
    band = np.deg2rad(rep.Settings().band_deg)
    t = np.arange(2001) * 0.01
    e = np.zeros((2001, 3))
    e[:, 0] = np.where(t < 2.0, 3.0, 0.2)  # inside the 1 deg band from 2 s
    e[(t >= 6.0) & (t < 11.5), 1] = 4.0  # knocked out by the gust, back 1.5 s after its end
    m = rep.tracking_metrics(_fake_run(e), sc, band)
    assert m["settling_before_gust_s"] == pytest.approx(2.0)
    assert m["recovery_after_gust_s"] == pytest.approx(1.5)
    assert m["peak_after_5s_deg"]["beta"] == pytest.approx(4.0)  # the env's peak_beta_rad, in deg
    assert m["rmse_deg"]["alpha"] == pytest.approx(np.sqrt(np.mean(e[:, 0] ** 2)))
    assert m["max_command_over_limit"] == pytest.approx(0.2)
    # a wider band settles at once
    assert rep.tracking_metrics(_fake_run(e), sc, np.deg2rad(5.0))["settling_before_gust_s"] == 0.0
    e[:, 2] = np.where(t < 4.9, 0.0, 2.0)  # leaves the band just before the gust: not settled by then
    assert rep.tracking_metrics(_fake_run(e), sc, band)["settling_before_gust_s"] == float("inf")
    assert rep.tracking_metrics(_fake_run(e, terminated=True), sc, band)["terminated"]


def test_scenarios_of_our_settings_are_the_registered_ones_and_probes_share_runs():
    ours = rep.scenarios(rep.Settings())
    assert ours["paper"] == get_scenario("paper") and ours["paper-no-fault"] == get_scenario("paper-no-fault")
    assert ours["paper-250Nm"].plant.moment_limit == (rep.LOW_INPUT_LIMIT,) * 3
    # the half-moment-limit probe runs `paper` at 250 N m: the anti-windup scenario itself, so the runs are shared
    half = rep.scenarios(dataclasses.replace(rep.Settings(), moment_limit=250.0))
    assert half["paper"] == ours["paper-250Nm"]
    wide = rep.scenarios(dataclasses.replace(rep.Settings(), output_limit_deg=(20.0, 20.0, 30.0)))
    np.testing.assert_allclose(np.rad2deg(wide["paper"].output_limit), [20.0, 20.0, 30.0])
    assert wide["paper-tight-output"] == ours["paper-tight-output"]
    # the sensitivity reruns leave out the tables-only turbulence runs
    assert not any(k.startswith("turbulence") for k in rep.plan(rep.Settings(), tables=False).groups)


def test_claims_follow_the_estimation_numbers():
    est = {"attitude_rms_deg": dict.fromkeys(rep.AXES, 0.1), "measurement_rms_deg": dict.fromkeys(rep.AXES, 0.5),
           "attitude_while_clipped_rms_deg": {"beta": 1.0}, "measurement_while_clipped_rms_deg": {"beta": 2.0},
           "fault_rms_deg": dict.fromkeys(rep.AXES, 0.5), "fault_error_rms_deg": dict.fromkeys(rep.AXES, 0.1),
           "d1_gust_rms": dict.fromkeys(rep.AXES, 0.05), "d1_gust_error_rms": dict.fromkeys(rep.AXES, 0.01),
           "d2_after_gust_rms": dict.fromkeys("pqr", 1.0), "d2_after_gust_error_rms": dict.fromkeys("pqr", 0.5)}
    good = {"settling_before_gust_s": 1.0, "recovery_after_gust_s": 1.0, "rmse_deg": dict.fromkeys(rep.AXES, 0.5),
            "saturation_pct": 0.0, "max_command_over_limit": 0.5}
    bad = dict(good, settling_before_gust_s=float("inf"), rmse_deg=dict.fromkeys(rep.AXES, 2.0))
    windup = {"paper": dict(good, terminated=False, saturation_pct=5.0),
              "paper-no-aux": dict(good, terminated=False, saturation_pct=50.0)}
    res = {"estimation": {"paper": {"paper": est}, "paper-no-fault": {"paper": est}, "paper-tight-output": {"paper": est}},
           "tracking": {"paper": {"paper": good, "backstepping": bad}, "paper-250Nm": windup}}
    s = rep.Settings()
    verdicts = [c["pass"] for c in rep._claims(res, "paper", s)]
    # d1 accurate, d2 not (0.5 > 0.3) twice, attitude, clipped, fault, inputs, settling, vs backstepping
    # x2, anti-windup
    assert verdicts == [True, False, False, True, True, True, True, True, True, True, True]
    # a laxer "accurate" threshold passes the d2 claims
    assert [c["pass"] for c in rep._claims(res, "paper", dataclasses.replace(s, accurate_fraction=0.6))][1:3] == [True, True]
    windup["paper"]["saturation_pct"] = 49.5  # a tie (within 2 %) is no improvement
    assert rep._claims(res, "paper", s)[-1]["pass"] is False
    res["estimation"]["paper"] = {}
    assert [c["pass"] for c in rep._claims(res, "paper", s)] == [False]


def test_json_report_is_plain_json():
    res = {"settings": rep.Settings(), "runs": {"big": 1},
           "tracking": {"paper": {"x": {"settling_before_gust_s": float("inf")}}}, "claims": {}}
    text = json.dumps(rep.json_report(res))
    data = json.loads(text)
    assert "runs" not in data and '"inf"' in text and data["settings"]["band_deg"] == 1.0
