"""``uavgym reproduce 003``: the paper-003 reproduction runs, writes its files and compares the right numbers.

To stay fast the module runs the reproduction (with its sensitivity reruns) once on 6.5-s versions of the two
scenarios (the Table-1 window still starts at 6 s); the full 20-s run is what ``uavgym reproduce 003`` prints.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json

import numpy as np
import pytest

from baselines.reproduction import PAPERS, run_reproduction
from baselines.reproduction import paper003
from uavgym.scenarios.quadrotor_trajectory import get_scenario

pytestmark = pytest.mark.slow

PNG = b"\x89PNG\r\n\x1a\n"


def _short(name):
    return dataclasses.replace(get_scenario(name), duration=6.5)


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    out = tmp_path_factory.mktemp("r003")
    paths = {"json": out / "r.json", "markdown": out / "r.md", "plots": out / "plots"}
    mp = pytest.MonkeyPatch()
    mp.setattr(paper003, "get_scenario", _short)
    # a window from 12 s does not fit the 6.5-s runs
    mp.setattr(paper003, "SENSITIVITY", tuple(p for p in paper003.SENSITIVITY if p.field != "window_from"))
    buffer = io.StringIO()
    try:
        with contextlib.redirect_stdout(buffer):
            rc = run_reproduction("3", json_path=paths["json"], plot_dir=paths["plots"], markdown_path=paths["markdown"])
    finally:
        mp.undo()
    return {"rc": rc, "stdout": buffer.getvalue(), "data": json.loads(paths["json"].read_text()), **paths}


def test_registered():
    assert PAPERS["003"][0] == "baselines.reproduction.paper003"


def test_stdout_has_the_papers_numbers_beside_ours(outputs):
    assert outputs["rc"] == 0
    text = outputs["stdout"]
    for value in ("0.0498", "0.0420", "0.0135", "0.0807", "0.3311", "0.1053"):
        assert value in text
    for label in ("ITBSSM", "ABS", "EVBSSM", "CLBS", "NPBSSM", "Table 1", "convergence"):
        assert label in text


def test_json_numbers(outputs):
    t1 = outputs["data"]["table1"]
    assert set(t1["ours"]) == set(paper003.CONTROLLERS)
    assert t1["paper_values"]["paper"] == {"rmse_x_m": 0.0498, "rmse_y_m": 0.0420, "rmse_z_m": 0.0498,
                                          "rmse_psi_rad": 0.0135, "sdte_m": 0.0807}
    for name, row in t1["ours"].items():
        assert set(row) == set(paper003.COLUMNS)
        assert all(isinstance(v, float) and 0 <= v < 1.0 for v in row.values()), (name, row)
    for col in paper003.COLUMNS:
        b = t1["best"][col]
        ours = {n: t1["ours"][n][col] for n in paper003.CONTROLLERS}
        assert b["best_ours"] == min(ours, key=ours.get)
        assert b["npbssm_best_ours"] == (b["best_ours"] == "paper")
        assert b["best_paper"] == "paper"  # NPBSSM is best in every column of the paper's table
    for claim in t1["claims"] + outputs["data"]["convergence"]["claims"]:
        assert claim["pass"] in (True, False)
    conv = outputs["data"]["convergence"]["ours"]
    assert conv["paper"]["initial_error_m"] == pytest.approx([0.5, 0.4, -5.4])


def test_metric_helpers_match_hand_computation():
    t = np.arange(0, 10.0, 1.0)
    e = np.zeros((10, 4))
    e[6:, 0] = [0.1, -0.1, 0.1, -0.1]
    e[6:, 2] = [0.3, 0.0, 0.0, 0.4]
    run = {"time": t, "tracking_error": e, "termination": None, "saturated": np.zeros((9, 4), bool)}
    params = paper003._params(paper003.Settings(), paper003.MAIN_SCENARIO)
    m = paper003.table1_metrics(run, 6.0, params)  # the env's episode metrics with the window from 6 s
    assert m["rmse_x_m"] == pytest.approx(0.1) and m["rmse_z_m"] == pytest.approx(np.sqrt(0.25 / 4))
    T = np.hypot(e[6:, 0], e[6:, 2])
    assert m["sdte_m"] == pytest.approx(np.std(T))
    assert paper003.table1_metrics(dict(run, termination="x"), 6.0, params)["sdte_m"] == float("inf")


def test_files_written(outputs):
    md = outputs["markdown"].read_text()
    assert md.startswith("## Paper 003") and "uavgym reproduce 003" in md and "| Controller |" in md
    assert "sensitivity" in md and "| Our choice |" in md
    names = {"paper_positions.png", "paper_tracking_error.png", "nominal_convergence.png", "paper_disturbance.png"}
    assert {p.name for p in outputs["plots"].iterdir()} >= names
    for n in names:
        assert (outputs["plots"] / n).read_bytes().startswith(PNG)
