"""Reproduction of paper 001: fixed-wing attitude control under gusts, sensor faults and I/O saturation.

Paper: Yuan, Wu, Shao, Chen, "Anti-saturation control of fixed-wing UAVs under disturbances and sensor
faults", Acta Aeronautica et Astronautica Sinica, 2025. The paper reports figures only; its claims are
checked here with our numbers. Controllers (:mod:`baselines.fixed_wing_attitude`): ``paper`` = the observer-based
anti-saturation backstepping (the expert), ``backstepping`` = traditional backstepping (the paper's
comparison), ``pid`` = a cascaded PI autopilot (ours).

Experiments on ``uavgym/FixedWingAttitude-v0`` (every controller of a scenario in one batch of the env's
vector env, :mod:`baselines.reproduction.runner`):

1. ``paper`` (seed 0; the scenario draws nothing random) and ``paper-no-fault``: the four controllers.
   Tracking RMSE over the run and peak |error| after ``steady_state_from`` = 5 s per axis (the env's
   ``rmse_<axis>_rad`` and ``peak_<axis>_rad``, in deg here); the time at an input limit (the env's
   ``saturation_pct``); ``settling_before_gust_s`` = the time after which all three errors stay inside the
   band (:class:`Settings`) up to the gust (:func:`uavgym.metrics.settling_time` on t < 5 s; inf if not
   settled by then); ``recovery_after_gust_s`` = the same from the end of the gust (10 s) to the end of the
   run; the largest |commanded moment| / u_bar_2; the fraction of time each measured attitude channel is
   clipped by the output saturation.
2. The expert's estimates against the truth the env reports: attitude (chi1_hat - chi1) overall and while
   the output saturation clips a channel, beside the raw measurement's error (y1 - chi1); the fault
   (s_hat - s); d1 (the lumped alpha/beta/mu-rate disturbance, i.e. what the gust does) over the gust,
   5-10 s; d2 (the lumped rate disturbance relative to the nominal model) after the gust, 12-20 s.
3. ``turbulence-light`` / ``-moderate`` / ``-severe``, :data:`TURBULENCE_SEEDS`: RMSE per axis, mean over seeds.

Claims pass by our thresholds (the paper gives none, :class:`Settings`): an estimate is "accurate" when its
RMS error is below ``accurate_fraction`` of the RMS of what it estimates.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping

import numpy as np

from baselines.fixed_wing_attitude import (
    CascadedPID, ObserverBackstepping, SlowFaultObserverBackstepping, TraditionalBackstepping,
)
from baselines.reproduction.report import (
    TIE_REL, FigureWriter, Probe, Table, claim, claims_table, format_value, lower, probe, results_json, seconds,
)
from baselines.reproduction.runner import Group, Plan, Trajectory, episode_metrics, group
from uavgym import metrics
from uavgym.plants.fixed_wing_attitude import FixedWingParams, inverse_inertia, isa_density
from uavgym.scenarios.fixed_wing_attitude import FixedWingScenario, get_scenario

PAPER = "001"
TITLE = "Anti-saturation control of fixed-wing UAVs under disturbances and sensor faults"
ENV_ID = "uavgym/FixedWingAttitude-v0"
SEED = 0
TURBULENCE_SEEDS = (0, 1, 2)
CONTROLLERS = ("paper", "paper-k1", "backstepping", "pid")
LABELS = {"paper": "proposed (kappa = A1 = 10)", "paper-k1": "proposed, kappa = 1 (ours)",
          "backstepping": "traditional backstepping", "pid": "cascaded PID (ours)",
          "paper-no-aux": "proposed without the auxiliary system"}
EXPERTS = ("paper", "paper-k1")
WINDUP = ("paper", "paper-no-aux", "backstepping")
LOW_INPUT_LIMIT = 250.0
"""u_bar_2 (N m) of the anti-windup run (ours): low enough that the gust drives the moments into the limit."""
TIGHT_OUTPUT_LIMIT_DEG = (8.0, 9.0, 14.0)
"""u_bar_1 (deg) of the output-saturation stress run (ours): below the beta and mu references' final values
(10 and 15 deg), so the measured beta and mu stay clipped once the references are reached."""
AXES = ("alpha", "beta", "mu")
GUST_WINDOW = (5.0, 10.0)
AFTER_GUST = 12.0
PAPER_CONVERGENCE_S = 5.0
ESTIMATES = ("attitude_estimate", "fault_estimate", "d1_estimate", "disturbance_estimate")
"""The expert's read-outs recorded every step (chi1_hat, s_hat, d1_hat, d2_hat)."""


@dataclass(frozen=True)
class Settings:
    """Our choices that the claims depend on (the paper gives none of them).

    :param fault_gain: kappa of the expert's fault observer (1/s; our mapping of the paper's A1 = 10)
    :param output_limit_deg: u_bar_1, the output saturation of alpha, beta, mu (deg)
    :param moment_limit: u_bar_2, the input saturation of each control moment (N m)
    :param band_deg: the settling band of all three errors (deg; twice the fault amplitude)
    :param accurate_fraction: an estimate is accurate when its RMS error is below this fraction of the
        estimated signal's RMS
    :param tie: the tie tolerance (:data:`baselines.reproduction.report.TIE_REL`)
    """

    fault_gain: float = ObserverBackstepping.KAPPA
    output_limit_deg: tuple[float, float, float] = tuple(
        round(float(v), 9) for v in np.rad2deg(get_scenario("paper").output_limit))
    moment_limit: float = FixedWingParams().moment_limit[0]
    band_deg: float = 1.0
    accurate_fraction: float = 0.3
    tie: float = TIE_REL


SENSITIVITY: tuple[Probe, ...] = (
    probe("output_limit_deg", "output limits u_bar_1 of `paper` (deg)", Settings.output_limit_deg,
          ((20.0, 20.0, 30.0), "the reconstruction's proposal"), half=False, double=False,
          note="half and double not rerun (run time); the stress run paper-tight-output is a tighter limit"),
    probe("moment_limit", "moment limit u_bar_2 of `paper` (N m)", Settings.moment_limit, double=False,
          note="double not rerun (run time); the reconstruction proposes our 500 N m"),
    probe("band_deg", "settling band (deg)", Settings.band_deg),
    probe("accurate_fraction", "'accurate' threshold (fraction of the signal's RMS)", Settings.accurate_fraction),
    probe("tie", "tie tolerance (fraction of the larger)", Settings.tie),
)
"""The sensitivity table's probes. The fault-observer gain (our mapping kappa = A1 = 10) is not probed here:
the claims are checked on a second expert with kappa = 1 (``paper-k1``)."""

FACTORIES: dict[str, tuple[Callable[..., Any], dict[str, Any]]] = {
    "paper-k1": (SlowFaultObserverBackstepping, {}),
    "backstepping": (TraditionalBackstepping, {}),
    "pid": (CascadedPID, {}),
}


# ----------------------------------------------------------------------------------------------------------
# scenarios and runs


def _moment_limit(sc: FixedWingScenario, limit: float) -> FixedWingScenario:
    """``sc`` (``paper``) with every moment limit ``limit`` (N m), named ``paper-<limit>Nm``; ``sc`` itself
    at its own limit."""
    if tuple(sc.plant.moment_limit) == (limit,) * 3:
        return sc
    return replace(sc, name=f"paper-{limit:g}Nm", plant=replace(sc.plant, moment_limit=(float(limit),) * 3),
                   description=f"ours: paper with {limit:g} N m moment limits")


def scenarios(s: Settings) -> dict[str, FixedWingScenario]:
    """``paper`` (with the settings' limits), ``paper-no-fault``, the output-saturation stress run and the
    anti-windup run (the last three from the scenarios' own limits)."""
    base = get_scenario("paper")
    paper = base
    out = tuple(float(v) for v in np.deg2rad(s.output_limit_deg))
    if not np.array_equal(out, base.output_limit):
        paper = replace(paper, output_limit=out)
    return {
        "paper": _moment_limit(paper, s.moment_limit),
        "paper-no-fault": get_scenario("paper-no-fault"),
        "paper-tight-output": replace(base, name="paper-tight-output",
                                      output_limit=tuple(float(v) for v in np.deg2rad(TIGHT_OUTPUT_LIMIT_DEG)),
                                      description="ours: paper with output limits below the beta and mu references"),
        "paper-250Nm": _moment_limit(base, LOW_INPUT_LIMIT),
    }


def _run(sc: FixedWingScenario, name: str, s: Settings, seeds: tuple[int, ...] = (SEED,)) -> Group:
    if name in ("paper", "paper-no-aux"):
        return group(ENV_ID, sc, ObserverBackstepping, seeds=seeds, record=ESTIMATES, fault_gain=s.fault_gain,
                     auxiliary=name == "paper")
    factory, kwargs = FACTORIES[name]
    record = ESTIMATES if factory is SlowFaultObserverBackstepping else ()
    return group(ENV_ID, sc, factory, seeds=seeds, record=record, **kwargs)


def plan(s: Settings, tables: bool = True) -> Plan:
    """Every controller on ``paper``, ``paper-no-fault`` and the stress run; the anti-windup trio on 250 N m;
    with ``tables`` (no claim reads them) also the PID's runs and every controller on the three turbulence
    scenarios, :data:`TURBULENCE_SEEDS`."""
    sc = scenarios(s)
    groups = {f"{n}:{k}": _run(sc[n], k, s) for n in ("paper", "paper-no-fault", "paper-tight-output")
              for k in CONTROLLERS if tables or k != "pid"}
    groups.update({f"paper-250Nm:{k}": _run(sc["paper-250Nm"], k, s) for k in WINDUP})
    for level in ("light", "moderate", "severe") if tables else ():
        turb = get_scenario(f"turbulence-{level}")
        groups.update({f"turbulence-{level}:{k}": _run(turb, k, s, TURBULENCE_SEEDS) for k in CONTROLLERS})
    return Plan(groups)


# ----------------------------------------------------------------------------------------------------------
# measuring


def tracking_metrics(tr: Trajectory, scenario: FixedWingScenario, band: float) -> dict[str, Any]:
    """Tracking, settling and saturation numbers of one run (angles in deg, times in s; ``band`` in rad)."""
    if tr["termination"] is not None:
        inf = float("inf")
        return {"terminated": True, "rmse_deg": dict.fromkeys(AXES, inf), "peak_after_5s_deg": dict.fromkeys(AXES, inf),
                "settling_before_gust_s": inf, "recovery_after_gust_s": inf}
    env = episode_metrics(ENV_ID, scenario, tr)
    t, e = tr["time"], tr["tracking_error"]
    gust = scenario.gust
    before = t < (gust.start if gust is not None else scenario.duration)
    settle = metrics.settling_time(t[before], e[before], band=band)
    if np.isfinite(settle) and np.max(np.abs(e[before][-1])) >= band:
        settle = float("inf")
    recovery = (metrics.settling_time(t, e, band=band, t0=gust.start + gust.duration) if gust is not None
                else float("nan"))
    limit = scenario.plant.input_limit
    return {
        "terminated": False,
        "rmse_deg": {a: float(np.rad2deg(env[f"rmse_{a}_rad"])) for a in AXES},
        "peak_after_5s_deg": {a: float(np.rad2deg(env[f"peak_{a}_rad"])) for a in AXES},
        "settling_before_gust_s": settle,
        "recovery_after_gust_s": recovery,
        "saturation_pct": env["saturation_pct"],
        "max_command_over_limit": float(np.max(np.abs(tr["commanded_input"]) / limit)),
        "output_saturated_pct": dict(zip(AXES, (100.0 * tr["output_saturated"].mean(axis=0)).tolist())),
    }


def estimation_metrics(tr: Trajectory) -> dict[str, Any]:
    """The expert's estimation errors against the truth (deg, rad/s, rad/s^2). Estimates are made at the
    control instants t_0..t_(K-1); the truth signals' own RMS is over the whole record."""
    t = tr["time"]
    k = t[:-1]
    chi, meas = tr["chi1"], tr["measured_attitude"]
    hat = tr["attitude_estimate"]
    clipped = tr["output_saturated"]
    out: dict[str, Any] = {
        "attitude_rms_deg": dict(zip(AXES, np.rad2deg(metrics.rmse_per_axis(hat - chi[:-1])).tolist())),
        "measurement_rms_deg": dict(zip(AXES, np.rad2deg(metrics.rmse_per_axis(meas - chi)).tolist())),
    }
    sat_est, sat_meas = {}, {}
    for i, a in enumerate(AXES):
        c = clipped[:, i]
        if c.any():
            sat_est[a] = float(np.rad2deg(metrics.rmse_per_axis(hat[c, i] - chi[:-1][c, i])[0]))
            sat_meas[a] = float(np.rad2deg(metrics.rmse_per_axis(meas[:-1][c, i] - chi[:-1][c, i])[0]))
    out["attitude_while_clipped_rms_deg"], out["measurement_while_clipped_rms_deg"] = sat_est, sat_meas
    fault = tr["fault"]
    out["fault_rms_deg"] = dict(zip(AXES, np.rad2deg(metrics.rmse_per_axis(fault)).tolist()))
    out["fault_error_rms_deg"] = dict(zip(AXES, np.rad2deg(metrics.rmse_per_axis(tr["fault_estimate"] - fault[:-1])).tolist()))
    g, gk = (t >= GUST_WINDOW[0]) & (t <= GUST_WINDOW[1]), (k >= GUST_WINDOW[0]) & (k <= GUST_WINDOW[1])
    d1 = tr["d1"]
    out["d1_gust_rms"] = dict(zip(AXES, metrics.rmse_per_axis(d1[g]).tolist()))
    out["d1_gust_error_rms"] = dict(zip(AXES, metrics.rmse_per_axis(tr["d1_estimate"][gk] - d1[:-1][gk]).tolist()))
    a, ak = t >= AFTER_GUST, k >= AFTER_GUST
    d2 = tr["d2"]
    out["d2_after_gust_rms"] = dict(zip(("p", "q", "r"), metrics.rmse_per_axis(d2[a]).tolist()))
    out["d2_after_gust_error_rms"] = dict(zip(("p", "q", "r"), metrics.rmse_per_axis(tr["estimate"][ak] - d2[:-1][ak]).tolist()))
    return out


def _ratio(err: dict[str, float], ref: dict[str, float]) -> dict[str, float]:
    return {k: err[k] / ref[k] if ref[k] > 0 else float("inf") for k in err}


def assemble(s: Settings, out: Mapping[str, list[Trajectory]]) -> dict[str, Any]:
    """The numbers of every run and the paper's claims checked against them."""
    sc = scenarios(s)
    band = float(np.deg2rad(s.band_deg))
    res: dict[str, Any] = {"settings": s, "runs": {}, "tracking": {}, "estimation": {}, "claims": {}}
    for name in ("paper", "paper-no-fault", "paper-tight-output", "paper-250Nm"):
        names = WINDUP if name == "paper-250Nm" else CONTROLLERS
        runs = {k: out[f"{name}:{k}"][0] for k in names if f"{name}:{k}" in out}
        res["runs"][name] = runs
        res["tracking"][name] = {k: tracking_metrics(r, sc[name], band) for k, r in runs.items()}
        if name != "paper-250Nm":
            res["estimation"][name] = {k: estimation_metrics(runs[k]) for k in EXPERTS if runs[k]["termination"] is None}
    turb: dict[str, Any] = {}
    for level in ("light", "moderate", "severe") if "turbulence-light:paper" in out else ():
        turb_sc = get_scenario(f"turbulence-{level}")
        turb[level] = {}
        for k in CONTROLLERS:
            ok = [tr for tr in out[f"turbulence-{level}:{k}"] if tr["termination"] is None]
            rmse = (np.mean([[np.rad2deg(episode_metrics(ENV_ID, turb_sc, tr)[f"rmse_{a}_rad"]) for a in AXES]
                             for tr in ok], axis=0) if ok else np.full(3, np.inf))
            turb[level][k] = {"rmse_deg": dict(zip(AXES, rmse.tolist())), "terminated": len(TURBULENCE_SEEDS) - len(ok)}
    res["turbulence"] = turb
    res["claims"] = {k: _claims(res, k, s) for k in EXPERTS}
    return res


def claims(res: dict[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """The checked claims by expert."""
    return res["claims"]


def _fmt3(d: dict[str, float], digits: int = 2) -> str:
    return " / ".join(f"{v:.{digits}f}" for v in d.values())


def _claims(res: dict[str, Any], expert: str, s: Settings) -> list[dict[str, Any]]:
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
    acc = s.accurate_fraction
    tight = res["estimation"]["paper-tight-output"].get(expert)
    if tight is None:
        clip_text, clip_ok = "the expert's run terminated", False
    else:
        clip_e, clip_m = tight["attitude_while_clipped_rms_deg"], tight["measurement_while_clipped_rms_deg"]
        clip_text = ", ".join(f"{a} {clip_e[a]:.2f} vs {clip_m[a]:.2f}" for a in clip_e) + " deg"
        clip_ok = bool(clip_e) and all(clip_e[a] < clip_m[a] for a in clip_e)
    return [
        claim("the disturbance observer estimates the gust (d1, 5-10 s)", "accurately (figures)",
              f"error / signal RMS = {_fmt3(d1r)} (alpha / beta / mu)", all(v < acc for v in d1r.values())),
        claim("the disturbance observer estimates the time-varying d2 (12-20 s)", "accurately (figures)",
              f"error / signal RMS = {_fmt3(d2r)} (p / q / r)", all(v < acc for v in d2r.values())),
        claim("... d2 without the sensor faults (paper-no-fault, 12-20 s)", "accurately (figures)",
              f"error / signal RMS = {_fmt3(d2c)} (p / q / r)", all(v < acc for v in d2c.values())),
        claim("the state observer estimates the attitude despite the sensor faults (RMS < 1 deg, ours)",
              "effectively (figures)", f"RMS error {_fmt3(att)} deg (raw measurement {_fmt3(meas)})",
              all(att[a] < 1.0 for a in AXES)),
        claim("... and despite output saturation (stress run: estimate vs clipped reading while clipped)",
              "effectively (figures)", clip_text, clip_ok),
        claim("the fault observer estimates the sensor faults (error < 50 % of the fault, ours)",
              "bounded, slightly larger errors", f"error / fault RMS = {_fmt3(fr)}", all(v < 0.5 for v in fr.values())),
        claim("control inputs stay within the saturation limits", "smooth, within limits",
              f"time at a limit {p['saturation_pct']:.1f} %, max |tau| / u_bar_2 = {p['max_command_over_limit']:.2f}",
              p["max_command_over_limit"] <= 1.0),
        claim(f"the attitude settles within {PAPER_CONVERGENCE_S:g} s", "within 5 s (sideslip overshoot)",
              f"{seconds(p['settling_before_gust_s'])} s (band {s.band_deg:g} deg)",
              p["settling_before_gust_s"] <= PAPER_CONVERGENCE_S),
        claim("it settles faster than traditional backstepping", "better dynamic response and convergence",
              f"{seconds(p['settling_before_gust_s'])} vs {seconds(b['settling_before_gust_s'])} s; after the gust "
              f"{seconds(p['recovery_after_gust_s'])} vs {seconds(b['recovery_after_gust_s'])} s",
              lower(p["settling_before_gust_s"], b["settling_before_gust_s"], s.tie)),
        claim("it tracks better than traditional backstepping (RMSE per axis)", "better dynamic response",
              f"{_fmt3(p['rmse_deg'])} vs {_fmt3(b['rmse_deg'])} deg",
              all(lower(p["rmse_deg"][a], b["rmse_deg"][a], s.tie) for a in AXES)),
    ] + ([_windup_claim(res, s)] if expert == "paper" else [])


def _windup_claim(res: dict[str, Any], s: Settings) -> dict[str, Any]:
    """The anti-windup claim on the 250 N m run (the paper's expert with and without its auxiliary system)."""
    w = res["tracking"]["paper-250Nm"]
    on, off = w["paper"], w["paper-no-aux"]
    text = f"anti-windup ({LOW_INPUT_LIMIT:g} N m, ours): less time at the input limit with the auxiliary system"
    if on["terminated"] or off["terminated"]:
        return claim(text, "anti-windup capability", "a run terminated", False)
    return claim(text, "anti-windup capability",
                 f"{on['saturation_pct']:.1f} % vs {off['saturation_pct']:.1f} % without; RMSE "
                 f"{_fmt3(on['rmse_deg'])} vs {_fmt3(off['rmse_deg'])} deg",
                 lower(on["saturation_pct"], off["saturation_pct"], s.tie))


# ----------------------------------------------------------------------------------------------------------
# formatting


def tables(res: dict[str, Any]) -> list[Table]:
    """The reproduction's tables, in print order."""
    out = []
    for name, tracking in res["tracking"].items():
        rows = []
        for k, m in tracking.items():
            if m["terminated"]:
                rows.append([LABELS[k], "terminated"] + [""] * 7)
                continue
            rows.append([LABELS[k], _fmt3(m["rmse_deg"]), _fmt3(m["peak_after_5s_deg"]),
                         seconds(m["settling_before_gust_s"]), seconds(m["recovery_after_gust_s"]),
                         f"{m['saturation_pct']:.1f}", f"{m['max_command_over_limit']:.2f}",
                         _fmt3(m["output_saturated_pct"], 1)])
        out.append(Table(f"Scenario {name}: tracking (alpha / beta / mu)",
                         ["controller", "RMSE (deg)", "peak |e| t >= 5 s (deg)", "settling before the gust (s)",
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


def setup_lines(res: dict[str, Any]) -> list[str]:
    """The setup bullets of the report."""
    s: Settings = res["settings"]
    return [
        "chi1 = [alpha, beta, mu], moments as inputs, u_bar_2 = "
        f"{s.moment_limit:g} N m, u_bar_1 = {format_value(s.output_limit_deg)} deg (ours); "
        "Aerosonde coefficients, 86.7 kg (ours), V = 100 m/s, H = 3000 m; gust 1-cosine [30, 20, 10] m/s body "
        "axes, 5-10 s (start ours); faults 0.5 erf(k t) deg (our reading of the unit); Ts = 10 ms, 20 s (ours)",
        "measurement: faulty, clipped alpha/beta/mu and the rate gyros (ours: the paper measures chi1 only); "
        f"settling band {s.band_deg:g} deg (ours); accurate = error RMS < {100 * s.accurate_fraction:g} % of the "
        f"signal's RMS (ours); stress run paper-tight-output: u_bar_1 = {format_value(TIGHT_OUTPUT_LIMIT_DEG)} deg (ours); "
        f"anti-windup run paper-250Nm: u_bar_2 = {LOW_INPUT_LIMIT:g} N m (ours)",
    ]


def discussion(res: dict[str, Any]) -> str:
    """Where ours differs from the paper, with the numbers of this run."""
    s: Settings = res["settings"]
    tr, est = res["tracking"], res["estimation"]
    p, k1 = tr["paper"]["paper"], tr["paper"]["paper-k1"]
    ep = est["paper"].get("paper")
    fault_deg = float(np.rad2deg(np.max(np.abs(res["runs"]["paper"]["paper"]["fault"]))))
    fr = _ratio(ep["fault_error_rms_deg"], ep["fault_rms_deg"]) if ep else {}
    params = get_scenario("paper").plant
    qbar = 0.5 * float(isa_density(params.trim_altitude)) * params.trim_airspeed**2
    beta_err = np.deg2rad(fault_deg)
    moment = qbar * params.wing_area * params.span * beta_err * np.array([params.Cl_beta, 0.0, params.Cn_beta])
    roll_acc = abs(float((inverse_inertia(params) @ moment)[0]))
    calm = est["paper-no-fault"]
    d2c = {k: max(_ratio(v["d2_after_gust_error_rms"], v["d2_after_gust_rms"]).values()) for k, v in calm.items()}
    d2_signal = max(ep["d2_after_gust_rms"].values()) if ep else float("nan")
    tight = tr["paper-tight-output"]
    crashed = [f"{LABELS[k]} ({v['termination']})" for k, v in
               ((k, res["runs"]["paper-tight-output"][k]) for k in ("backstepping", "pid")) if v["termination"]]
    w_on, w_off = tr["paper-250Nm"]["paper"], tr["paper-250Nm"]["paper-no-aux"]
    windup = (f"{w_on['saturation_pct']:.1f} % of the time at the limit against {w_off['saturation_pct']:.1f} % "
              f"without it, at the price of a sideslip RMSE of {w_on['rmse_deg']['beta']:.2f} against "
              f"{w_off['rmse_deg']['beta']:.2f} deg") if not (w_on["terminated"] or w_off["terminated"]) else "a run terminated"
    sat_pct = ", ".join(f"{LABELS[k]} {v['saturation_pct']:.1f} %" for k, v in tr["paper"].items() if not v["terminated"])
    clip_k10 = p.get("output_saturated_pct", {})
    clip_k1 = k1.get("output_saturated_pct", {})
    return f"""
### Where ours differs from the paper, and why we think so

- **The sensor fault cannot be observed from the attitude measurement.** y1 = chi1 + s and
  chi1_dot = f1 + g1 chi2 + d1 with d1 unknown: a slowly varying s is matched exactly by a chi1 that differs
  by s and a d1 that differs by ds/dt, so no observer of this structure separates them (in the linearised
  error dynamics of ours the fault error tends to s itself). The attitude estimate therefore absorbs the
  fault, the expert tracks chi1 + s, and its alpha RMSE ({p['rmse_deg']['alpha']:.2f} deg) is of the size of the
  {fault_deg:.2f} deg fault; the fault estimate stays bounded but does not converge (error / fault RMS
  {_fmt3(fr)}).
- **A fast fault observer hurts.** With kappa = A1 = {s.fault_gain:g} 1/s (our mapping of the paper's A1) the fault
  observer takes every fast attitude innovation, including the gust's, for a fault; the attitude estimate then
  lags the gust, and the output limits clip {_fmt3(clip_k10, 1)} % of the time (alpha / beta / mu); it recovers
  from the gust in {seconds(p['recovery_after_gust_s'])} s. With kappa = 1 (ours, the `proposed, kappa = 1` rows)
  the expert tracks the three angles with RMSE {_fmt3(k1['rmse_deg'])} deg, is clipped
  {_fmt3(clip_k1, 1)} % of the time, and recovers in {seconds(k1['recovery_after_gust_s'])} s.
- **Faults leak into the d2 estimate.** The disturbance observer compares the gyros with f2 evaluated at
  the fault-corrected attitude; a {fault_deg:.2f} deg error in beta changes the rolling and yawing moments by
  C_lbeta, C_nbeta x qbar S b x {fault_deg:.2f} deg, {roll_acc:.2f} rad/s^2 of roll acceleration, against a d2 of
  {d2_signal:.2f} rad/s^2 RMS after the gust. Without faults (`paper-no-fault`) the largest d2 error / signal RMS
  is {", ".join(f"{v:.2f} ({LABELS[k]})" for k, v in d2c.items())}.
- **The gust (d1) is not estimated accurately** by either variant at our threshold: the observers'
  bandwidth (iota = {ObserverBackstepping.IOTA:g} rad/s, the paper's B1 by our mapping) is low for the gust's fast
  parts, and d1 in mu is small, so its ratio is large.
- **Rate gyros.** With y = chi1 only, chi2 and d1 enter as one sum g1 chi2 + d1 and cannot be told apart
  either; every controller here also gets the body rates (unfaulted).
- **Output saturation.** The stress run `paper-tight-output` (u_bar_1 = {format_value(TIGHT_OUTPUT_LIMIT_DEG)} deg,
  below the beta and mu references) keeps beta and mu clipped ({_fmt3(tight['paper'].get('output_saturated_pct', {}), 1)} %
  of the time for the expert): the one-sided innovation keeps the expert's estimate closer to the truth than
  the clipped reading; runs that ended there: {"; ".join(crashed) or "none"}.
- **Input saturation** with u_bar_2 = {s.moment_limit:g} N m (ours): time at a limit on `paper`: {sat_pct}.
  With {LOW_INPUT_LIMIT:g} N m (`paper-250Nm`, ours) the auxiliary system is exercised: {windup}.
- **The airframe is ours** (Aerosonde coefficients, mass scaled to trim at alpha = 1 deg; docs/MODELS.md): the
  paper's aircraft, output limits and gust timing are unknown, so only the claims' direction is checkable,
  and the sensitivity table shows which verdicts hang on our kappa mapping and limits.
"""


def json_report(res: dict[str, Any]) -> dict[str, Any]:
    """Every number and claim (without the trajectories)."""
    return results_json(PAPER, TITLE, {k: v for k, v in res.items() if k != "settings"},
                        settings=vars(res["settings"]))


def plot(res: dict[str, Any], plot_dir: str | os.PathLike[str]) -> list[str]:
    """PNGs (angles in deg, time in s); matplotlib imported here (Agg)."""
    figures = FigureWriter(plot_dir, dpi=100)
    plt, save = figures.plt, figures.save
    runs = res["runs"]["paper"]
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    r0 = runs["paper"]
    for i, a in enumerate(AXES):
        for k, r in runs.items():
            ax[i].plot(r["time"], np.rad2deg(r["chi1"][:, i]), lw=1, label=LABELS[k])
        ax[i].plot(r0["time"], np.rad2deg(r0["reference"][:, i]), "k--", lw=1, label="reference")
        ax[i].plot(r0["time"], np.rad2deg(r0["measured_attitude"][:, i]), color="0.6", lw=0.7, label="measured (proposed run)")
        ax[i].set_ylabel(f"{a} (deg)")
        ax[i].axvspan(*GUST_WINDOW, color="0.93")
    ax[0].legend(fontsize=7)
    ax[-1].set_xlabel("time (s)")
    save(fig, "001_attitude.png")
    tk = r0["time"][:-1]
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for i, a in enumerate(AXES):
        ax[i].plot(tk, np.rad2deg(r0["attitude_estimate"][:, i] - r0["chi1"][:-1, i]), label="chi1_hat - chi1")
        ax[i].plot(r0["time"], np.rad2deg(r0["fault"][:, i]), label="fault s")
        ax[i].plot(tk, np.rad2deg(r0["fault_estimate"][:, i]), label="s_hat")
        ax[i].set_ylabel(f"{a} (deg)")
    ax[0].legend(fontsize=7)
    ax[-1].set_xlabel("time (s)")
    save(fig, "001_estimates.png")
    fig, ax = plt.subplots(2, 3, figsize=(11, 6), sharex=True)
    for i in range(3):
        ax[0, i].plot(r0["time"], r0["d1"][:, i], label="d1")
        ax[0, i].plot(tk, r0["d1_estimate"][:, i], label="d1_hat")
        ax[0, i].set_title(f"d1 {AXES[i]} (rad/s)")
        ax[1, i].plot(r0["time"], r0["d2"][:, i], label="d2 (lumped)")
        ax[1, i].plot(tk, r0["estimate"][:, i], label="d2_hat")
        ax[1, i].set_title(f"d2 {'pqr'[i]} (rad/s^2)")
    ax[0, 0].legend(fontsize=7)
    ax[1, 0].legend(fontsize=7)
    save(fig, "001_disturbances.png")
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, name in enumerate(("L_c", "M_c", "N_c")):
        for k, r in runs.items():
            ax[i].plot(r["time"][:-1], r["applied_input"][:, i], lw=1, label=LABELS[k])
        ax[i].set_ylabel(f"{name} (N m)")
    ax[0].legend(fontsize=7)
    ax[-1].set_xlabel("time (s)")
    save(fig, "001_inputs.png")
    return figures.written


def terminated(res: dict[str, Any]) -> list[str]:
    """``"scenario/controller: reason"`` for every run that ended early (turbulence: the count)."""
    out = [f"{name}/{k}: {r['termination']}" for name, runs in res["runs"].items() for k, r in runs.items()
           if r["termination"]]
    out += [f"turbulence-{lvl}/{k}: {v['terminated']} of {len(TURBULENCE_SEEDS)}" for lvl, per in res["turbulence"].items()
            for k, v in per.items() if v["terminated"]]
    return out
