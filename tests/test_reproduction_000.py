"""``uavgym reproduce 000``: the paper-000 reproduction runs, writes its files, and its numbers make sense.

The reproduction (with its sensitivity reruns) runs once per module (a few seconds on two idle cores, hence
``slow``) and every test reads its outputs.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import pytest

from baselines.reproduction import PAPERS, normalize_paper, run_reproduction
from baselines.reproduction.paper000 import CONTROLLERS, M1_VALUES, OBSERVER_BASED

pytestmark = pytest.mark.slow

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
EXPECTED_PLOTS = {
    "paper_attitude.png", "paper_tracking_error.png", "paper_torque.png", "paper_disturbance.png",
    "step_roll.png", "m1_sweep.png",
}
PER_RUN_KEYS = {
    "termination", "steps", "settling_s", "settling_roll_s", "overshoot_roll_pct", "saturation_pct",
    "saturation_intervals", "saturation_first_s", "saturation_last_s", "saturation_initial_transient_only",
    "peak_torque_ratio", "input_tv_Nm", "max_error_after_t0_rad", "ss_rms_roll_rad", "ss_rms_rad",
    "ss_max_roll_rad", "dist_est_rms_axis_Nm", "dist_est_rel_pct", "diverged",
}


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    out = tmp_path_factory.mktemp("r000")
    paths = {"json": out / "r000.json", "markdown": out / "r000.md", "plots": out / "plots"}
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        rc = run_reproduction("000", json_path=paths["json"], plot_dir=paths["plots"], markdown_path=paths["markdown"])
    return {"rc": rc, "stdout": buffer.getvalue(), "data": json.loads(paths["json"].read_text()), **paths}


def _number(x):
    """A JSON number of the report: a float, or the string "inf" (a settling time that never settled)."""
    assert x == "inf" or isinstance(x, (int, float)), x
    return float(x)


def _check_run(run: dict, observer: bool) -> None:
    assert PER_RUN_KEYS <= set(run), PER_RUN_KEYS - set(run)
    assert run["termination"] is None and run["steps"] == 2000
    for key in ("settling_s", "settling_roll_s"):
        assert _number(run[key]) >= 0.0
    assert _number(run["settling_roll_s"]) <= _number(run["settling_s"])  # roll is one of the 3 axes
    assert 0.0 <= run["saturation_pct"] <= 100.0
    assert float(run["saturation_intervals"]).is_integer() and run["saturation_intervals"] >= 0
    assert (run["saturation_intervals"] == 0) == (run["saturation_pct"] == 0.0) == (run["saturation_first_s"] is None)
    assert isinstance(run["saturation_initial_transient_only"], bool)
    assert run["overshoot_roll_pct"] >= 0.0 and run["peak_torque_ratio"] > 0.0
    assert 0.0 < run["ss_rms_roll_rad"] <= run["ss_max_roll_rad"]
    if observer:
        assert len(run["dist_est_rms_axis_Nm"]) == 3
        assert all(0.0 <= v < 0.1 for v in run["dist_est_rms_axis_Nm"])  # N m, disturbances up to 0.5
        assert run["dist_est_rms_Nm"] == pytest.approx(math.hypot(*run["dist_est_rms_axis_Nm"]), rel=1e-12)
    else:
        assert run["dist_est_rms_axis_Nm"] is None and "dist_est_rms_Nm" not in run


def test_exit_code_and_stdout(outputs):
    assert outputs["rc"] == 0
    text = outputs["stdout"]
    for title in ("simulation table", "m1 sweep", "platform-test analogue", "claims"):
        assert title in text
    assert "0.0052" in text and "0.0068" in text  # the paper's steady-state RMS, printed beside ours


def test_json_structure(outputs):
    data = outputs["data"]
    assert data["paper"] == "000"
    assert {"setup", "simulation", "m1_sweep", "platform_step"} <= set(data)
    assert data["setup"]["settling_band_rad"] == pytest.approx(0.02)
    for section in ("simulation", "platform_step"):
        assert set(data[section]["ours"]) == set(CONTROLLERS)
        for name, run in data[section]["ours"].items():
            _check_run(run, observer=name in OBSERVER_BASED)
    assert set(data["m1_sweep"]["ours"]) == {f"{m1:g}" for m1 in M1_VALUES}
    for run in data["m1_sweep"]["ours"].values():
        _check_run(run, observer=True)
    for section in ("simulation", "m1_sweep", "platform_step"):
        claims = data[section]["claims"]
        assert claims
        for claim in claims:
            assert {"claim", "paper", "ours", "pass"} <= set(claim)
            assert claim["pass"] in (True, False, None)
    assert data["simulation"]["paper_values"]["ss_rms_roll_rad"] == {"paper": 0.0052, "literature": 0.0068}


def test_expert_properties(outputs):
    sim = outputs["data"]["simulation"]["ours"]
    expert, literature = sim["paper"], sim["literature"]
    assert expert["ss_rms_roll_rad"] < 0.01
    assert expert["ss_rms_rad"] < 0.01
    assert expert["overshoot_roll_pct"] < literature["overshoot_roll_pct"]
    assert math.isfinite(_number(expert["settling_s"]))
    step = outputs["data"]["platform_step"]["ours"]
    assert step["paper"]["overshoot_roll_pct"] < step["literature"]["overshoot_roll_pct"]


def test_sensitivity_reruns_the_claims_and_marks_flips(outputs):
    records = outputs["data"]["sensitivity"]
    probed = {r["parameter"] for r in records}
    assert {"virtual_limit", "torque_limit", "initial_attitude", "tie"} <= probed
    # the virtual-law limit the reconstruction proposes (2 rad/s) removes the overshoot advantage (issue 13)
    two = next(r for r in records if r["parameter"] == "virtual_limit" and r["value"] == 2.0)
    assert any(f["claim"] == "proposed overshoots less than literature (roll)" and f["ours"] and not f["here"]
               for f in two["flipped"])
    assert "sensitivity" in outputs["stdout"] and "Verdicts that flip" in outputs["markdown"].read_text()


def test_files_written(outputs):
    md = outputs["markdown"].read_text()
    assert md.startswith("## Paper 000")
    assert "uavgym reproduce 000" in md
    assert "| Metric |" in md
    assert "RECOVERED" not in md and "shared/papers" not in md
    plots = outputs["plots"]
    assert {p.name for p in plots.iterdir()} >= EXPECTED_PLOTS
    for name in EXPECTED_PLOTS:
        content = (plots / name).read_bytes()
        assert len(content) > 1000 and content.startswith(PNG_SIGNATURE)


def test_unknown_paper(capsys):
    assert run_reproduction("999") == 2
    err = capsys.readouterr().err
    assert "999" in err and all(key in err for key in PAPERS)
    assert run_reproduction("not-a-number") == 2


def test_paper_number_forms():
    assert normalize_paper("0") == normalize_paper("000") == normalize_paper(" 00 ") == "000"
    assert normalize_paper("abc") is None and normalize_paper("-1") is None
