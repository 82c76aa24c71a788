"""Reproduction of paper 001: fixed-wing attitude control under gusts, sensor faults and I/O saturation.

Paper: Yuan, Wu, Shao, Chen, "Anti-saturation control of fixed-wing UAVs under disturbances and sensor
faults", Acta Aeronautica et Astronautica Sinica, 2025 (seed ``001_dc63310d9494eb6a.txt``; RECOVERED.md
section 2). The paper reports figures only; its claims are checked here with our numbers. Controllers
(:mod:`baselines.fixed_wing`): ``paper`` = the observer-based anti-saturation backstepping (the expert),
``backstepping`` = traditional backstepping (the paper's comparison), ``pid`` = a cascaded PI autopilot (ours).

Experiments on ``uavgym/FixedWingAttitude-v0`` (every run uses the env's batch directly,
:class:`uavgym.envs.fixed_wing.FixedWingBatch`, the code the env steps):

1. ``paper`` (seed 0; the scenario draws nothing random) and ``paper-no-fault``: the three controllers.
   Tracking RMSE over the run and peak |error| after :data:`PEAK_FROM` s per axis; *convergence time* =
   the time after which all three errors stay inside the band (1 deg, twice the fault amplitude; ours)
   up to the gust (:func:`uavgym.metrics.settling_time` on t < 5 s; inf if not converged by then);
   *recovery time* = the same measured from the end of the gust (10 s) to the end of the run; the
   fraction of time any input is at its limit and the largest |commanded moment| / u_bar_2; the fraction
   of time each measured attitude channel is clipped by the output saturation.
2. The expert's estimates against the truth the env reports: attitude (chi1_hat - chi1) overall and while
   the output saturation clips a channel, beside the raw measurement's error (y1 - chi1); the fault
   (s_hat - s); d1 (the lumped alpha/beta/mu-rate disturbance, i.e. what the gust does) over the gust,
   5-10 s; d2 (the lumped rate disturbance relative to the nominal model) after the gust, 12-20 s.
3. ``turbulence-light`` / ``-moderate`` / ``-severe``, :data:`TURBULENCE_SEEDS`: RMSE per axis, mean over seeds.

Claims pass by our thresholds (the paper gives none): an estimate is "accurate" when its RMS error is below
:data:`ACCURATE_FRACTION` of the RMS of what it estimates; "A better than B" needs a difference above
:data:`TIE_REL`.
"""

from __future__ import annotations

import os
from dataclasses import replace
from functools import partial
from typing import Any, Callable

import numpy as np
from gymnasium.utils import seeding

from baselines.fixed_wing import (
    CascadedPID, ObserverBackstepping, SlowFaultObserverBackstepping, TraditionalBackstepping,
)
from baselines.reproduction.report import (
    FigureWriter, Table, claim, claims_table, lower, markdown_section, regenerate_intro, results_json, run_paper,
    seconds, text_section,
)
from uavgym import metrics
from uavgym.envs.fixed_wing import DEFAULT_REWARD, TERMINATION_REASONS, FixedWingBatch
from uavgym.plants.fixed_wing import FixedWingParams
from uavgym.scenarios.fixed_wing import FixedWingScenario, get_scenario

PAPER = "001"
TITLE = "Anti-saturation control of fixed-wing UAVs under disturbances and sensor faults"
SEED = 0
TURBULENCE_SEEDS = (0, 1, 2)
CONTROLLERS: dict[str, Callable] = {"paper": ObserverBackstepping,
                                    "paper-k1": SlowFaultObserverBackstepping,
                                    "backstepping": TraditionalBackstepping, "pid": CascadedPID}
LABELS = {"paper": "proposed (kappa = A1 = 10)", "paper-k1": "proposed, kappa = 1 (ours)",
          "backstepping": "traditional backstepping", "pid": "cascaded PID (ours)"}
EXPERTS = ("paper", "paper-k1")
LOW_INPUT_LIMIT = 250.0
"""u_bar_2 (N m) of the anti-windup run (ours): low enough that the gust drives the moments into the limit."""
WINDUP = {"paper": ObserverBackstepping, "paper-no-aux": partial(ObserverBackstepping, auxiliary=False),
          "backstepping": TraditionalBackstepping}
LABELS["paper-no-aux"] = "proposed without the auxiliary system"
TIGHT_OUTPUT_LIMIT = tuple(float(v) for v in np.deg2rad([8.0, 9.0, 14.0]))
"""u_bar_1 (rad) of the output-saturation stress run (ours): below the beta and mu references' final values
(10 and 15 deg), so the measured beta and mu stay clipped once the references are reached."""
AXES = ("alpha", "beta", "mu")
PEAK_FROM = 5.0
GUST_WINDOW = (5.0, 10.0)
AFTER_GUST = 12.0
ACCURATE_FRACTION = 0.3
"""An estimate counts as accurate when its RMS error is below this fraction of the signal's RMS (ours)."""
TIE_REL = 0.05
PAPER_CONVERGENCE_S = 5.0


# ----------------------------------------------------------------------------------------------------------
# running


def simulate(scenario: FixedWingScenario, factory: Callable, seeds: tuple[int, ...] = (SEED,)) -> dict[str, Any]:
    """One controller on ``len(seeds)`` copies (one batch), copy i seeded like ``env.reset(seed=seeds[i])``.

    Returns arrays over the control instants k = 0..K (C copies first): the truth at t_k (``time`` (K+1,),
    ``chi1``, ``reference``, ``error``, ``fault``, ``d1``, ``d2``, ``measured``), the controller's estimates
    made from the measurement at t_k (``chi1_hat``, ``s_hat``, ``d1_hat``, ``d2_hat``; NaN where it has none),
    and per period k < K ``commanded``, ``applied``, ``saturated``, ``output_saturated``; ``ended`` is the
    step at which a copy terminated (-1 if none) and ``reasons`` the reason texts.
    """
    n = len(seeds)
    batch = FixedWingBatch(scenario, n, DEFAULT_REWARD)
    batch.reset([seeding.np_random(s)[0] for s in seeds], list(range(n)))
    ctrl = factory(batch.spec, n)
    K = scenario.num_steps
    keys = ("chi1", "reference", "tracking_error", "fault", "d1", "d2", "measured_attitude")
    rec = {k: np.full((n, K + 1, 3), np.nan) for k in keys}
    est = {k: np.full((n, K + 1, 3), np.nan) for k in ("chi1_hat", "s_hat", "d1_hat", "d2_hat")}
    per = {k: np.zeros((n, K, 3), dtype=bool if "sat" in k else float)
           for k in ("commanded", "applied", "saturated", "output_saturated")}
    info = batch.truth()
    ended = np.full(n, -1)
    reasons: list[str] = []
    with np.errstate(all="ignore"):
        for k in range(K + 1):
            alive = ended < 0
            for key in keys:
                rec[key][alive, k] = info[key][alive]
            if k == K:
                break
            u = ctrl.act(batch.measurement())
            if isinstance(ctrl, ObserverBackstepping):  # the expert and its variant
                est["chi1_hat"][alive, k] = ctrl.attitude_estimate[alive]
                est["s_hat"][alive, k] = ctrl.fault_estimate[alive]
                est["d1_hat"][alive, k] = ctrl.d1_estimate[alive]
                est["d2_hat"][alive, k] = ctrl.disturbance_estimate[alive]
            _, code, _, info = batch.step(u)
            per["commanded"][alive, k] = u[alive]
            per["applied"][alive, k] = info["applied_input"][alive]
            per["saturated"][alive, k] = info["saturated"][alive]
            per["output_saturated"][alive, k] = info["output_saturated"][alive]
            for i in np.nonzero(alive & (code > 0))[0]:
                ended[i] = k + 1
                reasons.append(f"copy {i} at {(k + 1) * scenario.control_period:.2f} s: {TERMINATION_REASONS[int(code[i])]}")
    t = np.arange(K + 1) * scenario.control_period
    return {"time": t, **rec, "error": rec["tracking_error"], **est, **per, "ended": ended, "reasons": reasons,
            "limit": batch.limit}


def _rms(x: np.ndarray, axis: int = 0) -> np.ndarray:
    return np.sqrt(np.nanmean(x**2, axis=axis))


def tracking_metrics(run: dict[str, Any], scenario: FixedWingScenario, copy: int = 0) -> dict[str, Any]:
    """Tracking, convergence and saturation numbers of one copy (angles in deg, times in s)."""
    t, e = run["time"], run["error"][copy]
    band = scenario.convergence_band
    if run["ended"][copy] >= 0:
        inf = float("inf")
        return {"terminated": True, "rmse_deg": dict.fromkeys(AXES, inf), "peak_after_5s_deg": dict.fromkeys(AXES, inf),
                "convergence_s": inf, "recovery_after_gust_s": inf}
    gust = scenario.gust
    t_gust = gust.start if gust is not None else scenario.duration
    before = t < t_gust
    conv = metrics.settling_time(t[before], e[before], band=band)
    if np.isfinite(conv) and np.max(np.abs(e[before][-1])) >= band:
        conv = float("inf")
    recovery = (metrics.settling_time(t, e, band=band, t0=gust.start + gust.duration) if gust is not None
                else float("nan"))
    late = t >= PEAK_FROM
    rmse = np.rad2deg(metrics.rmse_per_axis(e))
    peak = np.rad2deg(np.max(np.abs(e[late]), axis=0))
    cmd = run["commanded"][copy]
    return {
        "terminated": False,
        "rmse_deg": dict(zip(AXES, rmse.tolist())),
        "peak_after_5s_deg": dict(zip(AXES, peak.tolist())),
        "convergence_s": conv,
        "recovery_after_gust_s": recovery,
        "input_limit_pct": 100.0 * metrics.saturation_occurrence(run["saturated"][copy]).fraction,
        "max_command_over_limit": float(np.max(np.abs(cmd) / run["limit"])),
        "output_saturated_pct": dict(zip(AXES, (100.0 * run["output_saturated"][copy].mean(axis=0)).tolist())),
    }


def low_input_scenario() -> FixedWingScenario:
    """``paper`` with u_bar_2 = :data:`LOW_INPUT_LIMIT` on every axis (ours)."""
    return replace(get_scenario("paper"), name="paper-250Nm", params=FixedWingParams(moment_limit=(LOW_INPUT_LIMIT,) * 3),
                   description="ours: paper with 250 N m moment limits")


def tight_output_scenario() -> FixedWingScenario:
    """``paper`` with :data:`TIGHT_OUTPUT_LIMIT` (ours)."""
    return replace(get_scenario("paper"), name="paper-tight-output", output_limit=TIGHT_OUTPUT_LIMIT,
                   description="ours: paper with output limits below the beta and mu references")


def estimation_metrics(run: dict[str, Any]) -> dict[str, Any]:
    """The expert's estimation errors against the truth (copy 0; deg, rad/s, rad/s^2)."""
    t = run["time"]
    c = 0
    chi, hat, meas = run["chi1"][c], run["chi1_hat"][c], run["measured_attitude"][c]
    clipped = np.zeros_like(chi, dtype=bool)
    clipped[:-1] = run["output_saturated"][c]
    out: dict[str, Any] = {
        "attitude_rms_deg": dict(zip(AXES, np.rad2deg(_rms(hat - chi)).tolist())),
        "measurement_rms_deg": dict(zip(AXES, np.rad2deg(_rms(meas - chi)).tolist())),
    }
    sat_est, sat_meas = {}, {}
    for i, a in enumerate(AXES):
        if clipped[:, i].any():
            sat_est[a] = float(np.rad2deg(_rms(hat[clipped[:, i], i] - chi[clipped[:, i], i])))
            sat_meas[a] = float(np.rad2deg(_rms(meas[clipped[:, i], i] - chi[clipped[:, i], i])))
    out["attitude_while_clipped_rms_deg"], out["measurement_while_clipped_rms_deg"] = sat_est, sat_meas
    s, s_hat = run["fault"][c], run["s_hat"][c]
    out["fault_rms_deg"] = dict(zip(AXES, np.rad2deg(_rms(s)).tolist()))
    out["fault_error_rms_deg"] = dict(zip(AXES, np.rad2deg(_rms(s_hat - s)).tolist()))
    g = (t >= GUST_WINDOW[0]) & (t <= GUST_WINDOW[1])
    d1, d1h = run["d1"][c], run["d1_hat"][c]
    out["d1_gust_rms"] = dict(zip(AXES, _rms(d1[g]).tolist()))
    out["d1_gust_error_rms"] = dict(zip(AXES, _rms(d1h[g] - d1[g]).tolist()))
    a = t >= AFTER_GUST
    d2, d2h = run["d2"][c], run["d2_hat"][c]
    out["d2_after_gust_rms"] = dict(zip(("p", "q", "r"), _rms(d2[a]).tolist()))
    out["d2_after_gust_error_rms"] = dict(zip(("p", "q", "r"), _rms(d2h[a] - d2[a]).tolist()))
    return out


def _ratio(err: dict[str, float], ref: dict[str, float]) -> dict[str, float]:
    return {k: err[k] / ref[k] if ref[k] > 0 else float("inf") for k in err}


def compute() -> dict[str, Any]:
    res: dict[str, Any] = {"runs": {}, "tracking": {}, "estimation": {}, "claims": {}}
    for sc in (get_scenario("paper"), get_scenario("paper-no-fault"), tight_output_scenario()):
        res["runs"][sc.name] = {k: simulate(sc, f) for k, f in CONTROLLERS.items()}
        res["tracking"][sc.name] = {k: tracking_metrics(r, sc) for k, r in res["runs"][sc.name].items()}
        res["estimation"][sc.name] = {k: estimation_metrics(res["runs"][sc.name][k]) for k in EXPERTS
                                      if res["runs"][sc.name][k]["ended"][0] < 0}
    sc = low_input_scenario()
    res["runs"][sc.name] = {k: simulate(sc, f) for k, f in WINDUP.items()}
    res["tracking"][sc.name] = {k: tracking_metrics(r, sc) for k, r in res["runs"][sc.name].items()}
    turb: dict[str, Any] = {}
    for level in ("light", "moderate", "severe"):
        sc = get_scenario(f"turbulence-{level}")
        turb[level] = {}
        for k, f in CONTROLLERS.items():
            r = simulate(sc, f, TURBULENCE_SEEDS)
            ok = r["ended"] < 0
            rmse = np.rad2deg(np.sqrt(np.nanmean(r["error"][ok] ** 2, axis=1))).mean(axis=0) if ok.any() else np.full(3, np.inf)
            turb[level][k] = {"rmse_deg": dict(zip(AXES, rmse.tolist())), "terminated": int((~ok).sum())}
    res["turbulence"] = turb
    res["claims"] = {k: _claims(res, k) for k in EXPERTS}
    return res


def _fmt3(d: dict[str, float], digits: int = 2) -> str:
    return " / ".join(f"{v:.{digits}f}" for v in d.values())


def _claims(res: dict[str, Any], expert: str) -> list[dict[str, Any]]:
    """The paper's claims, checked on ``expert`` (a key of :data:`EXPERTS`) in ``paper`` (the disturbance
    observer in ``paper-no-fault`` too; the output saturation in the stress run)."""
    if expert not in res["estimation"]["paper"] or expert not in res["estimation"]["paper-no-fault"]:
        return [claim("the expert flies paper and paper-no-fault to the end", "yes", "terminated", False)]
    est = res["estimation"]["paper"][expert]
    calm = res["estimation"]["paper-no-fault"][expert]
    tr = res["tracking"]["paper"]
    p, b = tr[expert], tr["backstepping"]
    d1r = _ratio(est["d1_gust_error_rms"], est["d1_gust_rms"])
    d2r = _ratio(est["d2_after_gust_error_rms"], est["d2_after_gust_rms"])
    d2c = _ratio(calm["d2_after_gust_error_rms"], calm["d2_after_gust_rms"])
    fr = _ratio(est["fault_error_rms_deg"], est["fault_rms_deg"])
    att, meas = est["attitude_rms_deg"], est["measurement_rms_deg"]
    tight = res["estimation"]["paper-tight-output"].get(expert)
    if tight is None:
        clip_text, clip_ok = "the expert's run terminated", False
    else:
        clip_e, clip_m = tight["attitude_while_clipped_rms_deg"], tight["measurement_while_clipped_rms_deg"]
        clip_text = ", ".join(f"{a} {clip_e[a]:.2f} vs {clip_m[a]:.2f}" for a in clip_e) + " deg"
        clip_ok = bool(clip_e) and all(clip_e[a] < clip_m[a] for a in clip_e)
    return [
        claim("the disturbance observer estimates the gust (d1, 5-10 s)", "accurately (figures)",
              f"error / signal RMS = {_fmt3(d1r)} (alpha / beta / mu)", all(v < ACCURATE_FRACTION for v in d1r.values())),
        claim("the disturbance observer estimates the time-varying d2 (12-20 s)", "accurately (figures)",
              f"error / signal RMS = {_fmt3(d2r)} (p / q / r)", all(v < ACCURATE_FRACTION for v in d2r.values())),
        claim("... d2 without the sensor faults (paper-no-fault, 12-20 s)", "accurately (figures)",
              f"error / signal RMS = {_fmt3(d2c)} (p / q / r)", all(v < ACCURATE_FRACTION for v in d2c.values())),
        claim("the state observer estimates the attitude despite the sensor faults (RMS < 1 deg, ours)",
              "effectively (figures)", f"RMS error {_fmt3(att)} deg (raw measurement {_fmt3(meas)})",
              all(att[a] < 1.0 for a in AXES)),
        claim("... and despite output saturation (stress run: estimate vs clipped reading while clipped)",
              "effectively (figures)", clip_text, clip_ok),
        claim("the fault observer estimates the sensor faults (error < 50 % of the fault, ours)",
              "bounded, slightly larger errors", f"error / fault RMS = {_fmt3(fr)}", all(v < 0.5 for v in fr.values())),
        claim("control inputs stay within the saturation limits", "smooth, within limits",
              f"time at a limit {p['input_limit_pct']:.1f} %, max |tau| / u_bar_2 = {p['max_command_over_limit']:.2f}",
              p["max_command_over_limit"] <= 1.0),
        claim(f"the attitude converges within {PAPER_CONVERGENCE_S:g} s", "within 5 s (sideslip overshoot)",
              f"{seconds(p['convergence_s'])} s (band 1 deg)", p["convergence_s"] <= PAPER_CONVERGENCE_S),
        claim("it converges faster than traditional backstepping", "better dynamic response and convergence",
              f"{seconds(p['convergence_s'])} vs {seconds(b['convergence_s'])} s; after the gust "
              f"{seconds(p['recovery_after_gust_s'])} vs {seconds(b['recovery_after_gust_s'])} s",
              lower(p["convergence_s"], b["convergence_s"], TIE_REL)),
        claim("it tracks better than traditional backstepping (RMSE per axis)", "better dynamic response",
              f"{_fmt3(p['rmse_deg'])} vs {_fmt3(b['rmse_deg'])} deg",
              all(lower(p["rmse_deg"][a], b["rmse_deg"][a], TIE_REL) for a in AXES)),
    ] + ([_windup_claim(res)] if expert == "paper" else [])


def _windup_claim(res: dict[str, Any]) -> dict[str, Any]:
    """The anti-windup claim on the 250 N m run (the paper's expert with and without its auxiliary system)."""
    w = res["tracking"]["paper-250Nm"]
    on, off = w["paper"], w["paper-no-aux"]
    if on["terminated"] or off["terminated"]:
        return claim("anti-windup (250 N m, ours): less time at the input limit with the auxiliary system",
                     "anti-windup capability", "a run terminated", False)
    return claim("anti-windup (250 N m, ours): less time at the input limit with the auxiliary system",
                 "anti-windup capability",
                 f"{on['input_limit_pct']:.1f} % vs {off['input_limit_pct']:.1f} % without; RMSE "
                 f"{_fmt3(on['rmse_deg'])} vs {_fmt3(off['rmse_deg'])} deg",
                 lower(on["input_limit_pct"], off["input_limit_pct"], TIE_REL))


# ----------------------------------------------------------------------------------------------------------
# formatting


def tables(res: dict[str, Any]) -> list[Table]:
    out = []
    for name, tracking in res["tracking"].items():
        rows = []
        for k, m in tracking.items():
            if m["terminated"]:
                rows.append([LABELS[k], "terminated"] + [""] * 7)
                continue
            rows.append([LABELS[k], _fmt3(m["rmse_deg"]), _fmt3(m["peak_after_5s_deg"]), seconds(m["convergence_s"]),
                         seconds(m["recovery_after_gust_s"]), f"{m['input_limit_pct']:.1f}",
                         f"{m['max_command_over_limit']:.2f}", _fmt3(m["output_saturated_pct"], 1)])
        out.append(Table(f"Scenario {name}: tracking (alpha / beta / mu)",
                         ["controller", "RMSE (deg)", "peak |e| t >= 5 s (deg)", "convergence (s)",
                          "recovery after gust (s)", "at input limit (%)", "max |tau|/u_bar_2",
                          "output clipped (%)"], rows))
    for name, by_expert in res["estimation"].items():
        rows = []
        for k, e in by_expert.items():
            clipped = ", ".join(f"{a} {v:.3f} (raw {e['measurement_while_clipped_rms_deg'][a]:.3f})"
                                for a, v in e["attitude_while_clipped_rms_deg"].items()) or "never clipped"
            rows.append([LABELS[k], _fmt3(e["attitude_rms_deg"], 3) + " (raw " + _fmt3(e["measurement_rms_deg"], 3) + ")",
                         clipped, _fmt3(e["fault_error_rms_deg"], 3) + " (s: " + _fmt3(e["fault_rms_deg"], 3) + ")",
                         _fmt3(e["d1_gust_error_rms"], 4) + " (d1: " + _fmt3(e["d1_gust_rms"], 4) + ")",
                         _fmt3(e["d2_after_gust_error_rms"], 3) + " (d2: " + _fmt3(e["d2_after_gust_rms"], 3) + ")"])
        out.append(Table(f"Scenario {name}: estimation errors (RMS per channel; the estimated signal's RMS in brackets)",
                         ["expert", "attitude (deg)", "attitude while clipped (deg)", "fault (deg)",
                          "d1, 5-10 s (rad/s)", "d2, 12-20 s (rad/s^2)"], rows))
    rows = [[lvl] + [(_fmt3(v["rmse_deg"]) + (f" ({v['terminated']} terminated)" if v["terminated"] else ""))
                     for v in res["turbulence"][lvl].values()] for lvl in res["turbulence"]]
    out.append(Table(f"Dryden turbulence instead of the gust: RMSE alpha / beta / mu (deg), mean of seeds {TURBULENCE_SEEDS}",
                     ["intensity"] + [LABELS[k] for k in CONTROLLERS], rows))
    for k in EXPERTS:
        out.append(claims_table(f"Claims of paper 001, checked on: {LABELS[k]}", res["claims"][k]))
    return out


def _setup_lines(res: dict[str, Any]) -> list[str]:
    return [
        "chi1 = [alpha, beta, mu], moments as inputs, u_bar_2 = 500 N m, u_bar_1 = [8, 12, 18] deg (ours); "
        "Aerosonde coefficients, 86.7 kg (ours), V = 100 m/s, H = 3000 m; gust 1-cosine [30, 20, 10] m/s body "
        "axes, 5-10 s (start ours); faults 0.5 erf(k t) deg (our reading of the unit); Ts = 10 ms, 20 s (ours)",
        "measurement: faulty, clipped alpha/beta/mu and the rate gyros (ours: the paper measures chi1 only); "
        "convergence band 1 deg (ours); accurate = error RMS < 30 % of the signal's RMS (ours); "
        "stress run paper-tight-output: u_bar_1 = [8, 9, 14] deg (ours); anti-windup run paper-250Nm: "
        "u_bar_2 = 250 N m (ours)",
    ]


def text_report(res: dict[str, Any]) -> str:
    """The plain-text report (stdout)."""
    return text_section(f"Paper 001: {TITLE}", _setup_lines(res), tables(res))


DISCUSSION = """
### Where ours differs from the paper, and why we think so

- **The sensor fault cannot be observed from the attitude measurement.** y1 = chi1 + s and
  chi1_dot = f1 + g1 chi2 + d1 with d1 unknown: a slowly varying s is matched exactly by a chi1 that differs
  by s and a d1 that differs by ds/dt, so no observer of this structure separates them (in the linearised
  error dynamics of ours the fault error tends to s itself). The attitude estimate therefore absorbs the
  fault, the expert tracks chi1 + s, and its residual alpha error is about the 0.5 deg fault; the fault
  estimate stays bounded by the fault but does not converge (error / fault RMS near 1 or above).
- **A fast fault observer hurts.** With kappa = A1 = 10 (our mapping of the paper's A1) the fault observer
  takes every fast attitude innovation, including the gust's, for a fault; the attitude estimate then
  lags the gust, the sideslip overshoots into the output limit and recovers only slowly. With kappa = 1
  (ours, the `proposed, kappa = 1` rows) the expert tracks all three angles to about the fault's size,
  never reaches the output limits in `paper`, and recovers from the gust at once.
- **Faults leak into the d2 estimate.** The disturbance observer compares the gyros with f2 evaluated at
  the fault-corrected attitude; a 0.5 deg error in beta changes the rolling and yawing moments by
  C_lbeta, C_nbeta x qbar S b x 0.5 deg, about 1.4 rad/s^2 of roll acceleration, more than the paper's d2.
  Without faults (`paper-no-fault`) the kappa = 1 expert estimates the lumped d2 to within 10 %
  after the gust; with kappa = 10 it does not (its fault estimate is not zero even without a fault).
- **The gust (d1) is not estimated accurately** by either variant at our threshold: the observers'
  bandwidth (iota = 2 rad/s, the paper's B1 by our mapping) is too low for the gust's fast parts, and d1 in
  mu is tiny, so its ratio is large.
- **Rate gyros.** With y = chi1 only, chi2 and d1 enter as one sum g1 chi2 + d1 and cannot be told apart
  either; every controller here also gets the body rates (unfaulted).
- **Output saturation.** With our u_bar_1 = [8, 12, 18] deg the limits engage only in the kappa = 10
  expert's overshoot; the stress run `paper-tight-output` (u_bar_1 = [8, 9, 14] deg, below the beta and mu
  references) keeps beta and mu clipped: the one-sided innovation keeps the expert's estimate closer to
  the truth than the clipped reading and the expert keeps flying, while traditional backstepping and the
  PID, which trust the clipped reading, roll past 90 deg of bank.
- **Input saturation is never reached** with u_bar_2 = 500 N m (ours): "inputs stay within the limits"
  holds trivially and the auxiliary anti-windup system is not exercised in `paper`. With 250 N m
  (`paper-250Nm`, ours) it is: the auxiliary system cuts the time the moments spend at their limit
  several-fold, at the price of a larger sideslip error while it holds the command back (the numbers are
  in the `paper-250Nm` table and the anti-windup claim).
- **The airframe is ours** (RECOVERED.md 2.2: Aerosonde coefficients, mass scaled to trim at 1 deg): the
  paper's aircraft, output limits and gust timing are unknown, so only the claims' direction is checkable.
"""


def markdown_report(res: dict[str, Any]) -> str:
    """The Markdown section of docs/REPRODUCTION.md."""
    return markdown_section(f"Paper 001: {TITLE}", regenerate_intro(PAPER), _setup_lines(res), tables(res), DISCUSSION)


def json_report(res: dict[str, Any]) -> dict[str, Any]:
    return results_json(PAPER, TITLE, res)


def plot(res: dict[str, Any], plot_dir: str | os.PathLike[str]) -> list[str]:
    """PNGs (angles in deg, time in s); matplotlib imported here (Agg)."""
    figures = FigureWriter(plot_dir, dpi=100)
    plt, save = figures.plt, figures.save
    runs = res["runs"]["paper"]
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    r0 = runs["paper"]
    for i, a in enumerate(AXES):
        for k, r in runs.items():
            ax[i].plot(r["time"], np.rad2deg(r["chi1"][0, :, i]), lw=1, label=LABELS[k])
        ax[i].plot(r0["time"], np.rad2deg(r0["reference"][0, :, i]), "k--", lw=1, label="reference")
        ax[i].plot(r0["time"], np.rad2deg(r0["measured_attitude"][0, :, i]), color="0.6", lw=0.7, label="measured (proposed run)")
        ax[i].set_ylabel(f"{a} (deg)")
        ax[i].axvspan(*GUST_WINDOW, color="0.93")
    ax[0].legend(fontsize=7)
    ax[-1].set_xlabel("time (s)")
    save(fig, "001_attitude.png")
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for i, a in enumerate(AXES):
        ax[i].plot(r0["time"], np.rad2deg(r0["chi1_hat"][0, :, i] - r0["chi1"][0, :, i]), label="chi1_hat - chi1")
        ax[i].plot(r0["time"], np.rad2deg(r0["fault"][0, :, i]), label="fault s")
        ax[i].plot(r0["time"], np.rad2deg(r0["s_hat"][0, :, i]), label="s_hat")
        ax[i].set_ylabel(f"{a} (deg)")
    ax[0].legend(fontsize=7)
    ax[-1].set_xlabel("time (s)")
    save(fig, "001_estimates.png")
    fig, ax = plt.subplots(2, 3, figsize=(11, 6), sharex=True)
    for i in range(3):
        ax[0, i].plot(r0["time"], r0["d1"][0, :, i], label="d1")
        ax[0, i].plot(r0["time"], r0["d1_hat"][0, :, i], label="d1_hat")
        ax[0, i].set_title(f"d1 {AXES[i]} (rad/s)")
        ax[1, i].plot(r0["time"], r0["d2"][0, :, i], label="d2 (lumped)")
        ax[1, i].plot(r0["time"], r0["d2_hat"][0, :, i], label="d2_hat")
        ax[1, i].set_title(f"d2 {'pqr'[i]} (rad/s^2)")
    ax[0, 0].legend(fontsize=7)
    ax[1, 0].legend(fontsize=7)
    save(fig, "001_disturbances.png")
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, name in enumerate(("L_c", "M_c", "N_c")):
        for k, r in runs.items():
            ax[i].plot(r["time"][:-1], r["applied"][0, :, i], lw=1, label=LABELS[k])
        ax[i].set_ylabel(f"{name} (N m)")
    ax[0].legend(fontsize=7)
    ax[-1].set_xlabel("time (s)")
    save(fig, "001_inputs.png")
    return figures.written


def _terminated(res: dict[str, Any]) -> list[str]:
    out = []
    for name, runs in res["runs"].items():
        for k, r in runs.items():
            out += [f"{name}/{k} {why}" for why in r["reasons"]]
    return out


def run(json_path: str | os.PathLike[str] | None = None, plot_dir: str | os.PathLike[str] | None = None,
        markdown_path: str | os.PathLike[str] | None = None) -> int:
    """Run paper 001's reproduction, print the tables, write the requested files; return 0."""
    return run_paper(compute, text_report, json_report, markdown_report, plot, json_path=json_path,
                     plot_dir=plot_dir, markdown_path=markdown_path, terminated=_terminated)
