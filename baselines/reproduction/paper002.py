"""Reproduction of paper 002: predictor + UDE control of time-delay systems, applied to quadrotors.

Paper: Sanz, Garcia, Zhong, Albertos, "Predictor-based control of a class of time-delay systems and its
application to quadrotors", IEEE Trans. Ind. Electron. 2017 (seed ``002_fd0f5d60fa87a668.txt``;
RECOVERED.md section 4). Controllers (:mod:`baselines.quadrotor_delay`): ``paper`` = predictor + UDE,
``ude`` = the original UDE without predictor, ``pid`` = PID with prefilter and the delay rule of [37],
``satpd`` = the bounded PD of [38].

Experiments (SISO ones on the ``siso`` scenario of ``uavgym/QuadrotorDelay-v0``: 0.2 rad step at 0.5 s,
-2 rad/s^2 load step at 5 s, b = 133.3, omega_c = 5 rad/s, Ts = 10 ms; the paper's h and T_f per figure):

- (a) Fig. 3, h = 70 ms, T_f = 0.1 s: original UDE vs proposed.
- (b) Fig. 4, h = 100 ms: proposed vs PID.
- (c) Fig. 5, +50 % delay error (plant 150 ms, both told 100 ms): PID vs proposed.
- (d) Fig. 6, T_f sweep with wind (filtered white noise) between 2 s and 5 s, h = 100 ms (ours), no load,
  over :data:`WIND_SEEDS`.
- (e) Fig. 7, delay uncertainty around h = 200 ms: plant delay 200 ms x (1 + delta), told 200 ms.
- (f) Fig. 8, MIMO hover (``paper-hover``): proposed vs bounded PD.
- Delay margin (ours): the largest plant delay, by bisection over whole control periods, for which each
  controller (told :data:`MARGIN_TOLD_DELAY`) stays bounded and settles, on ``siso`` without load.
- Hover RMS of roll and pitch (paper: 0.6 deg and 0.7 deg in a real flight) on ``paper-hover`` and ``flight``.

Definitions (ours; the paper reports figures, not numbers): *stable* = the episode is not terminated and
|e| stays below :data:`SETTLE_BAND` (5 % of the step) over the last :data:`SETTLE_WINDOW` s ("bounded and
settles"). For (c), where the paper's words are "unstable" / "remains stable", *stable (decaying)* also
accepts a bounded oscillation whose peak over the last window is below :data:`DECAY_RATIO` of the window
before (:func:`decaying`); "settled" is reported beside it. *Matches the reference model* = max |y - y_m| before the load step below :data:`MATCH_BAND`
(5 % of the step), y_m the response of (36) to r(t - h1) (:func:`baselines.quadrotor_delay.reference_model_response`).
*IAE* = integral of |e| over the run (rad s). A claim "A better than B" passes only when they differ by more
than :data:`TIE_REL`.

Every run uses the env's batch directly (:class:`uavgym.envs.quadrotor_delay.DelayBatch`, the same code the
env steps), so several seeds run as one batch.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any, Callable

import numpy as np
from gymnasium.utils import seeding

from baselines.quadrotor_delay import DelayPID, OriginalUDE, PredictorUDE, SaturatedPD, reference_model_response
from baselines.reproduction.report import (
    FigureWriter, Table, claim, claims_table, lower, markdown_section, results_json, run_paper, text_section,
)
from uavgym import metrics
from uavgym.effects.delay import TimeDelay
from uavgym.envs.quadrotor_delay import DEFAULT_REWARD, DelayBatch
from uavgym.scenarios.quadrotor_delay import GUST_ACCELERATION, SISO_GUST, DelayScenario, get_scenario

PAPER = "002"
TITLE = "Predictor-based control of a class of time-delay systems and its application to quadrotors"
SEED = 0
WIND_SEEDS = (0, 1, 2)
"""Seeds of the wind realisations in (d) (the same three for every T_f)."""

SETTLE_WINDOW = 2.0
"""Length (s) of the final window of the stability criterion (ours)."""
SETTLE_FRAC = 0.05
DECAY_RATIO = 0.9
"""A final-window peak below this times the previous window's peak counts as a decaying oscillation (ours)."""
MATCH_FRAC = 0.05
TIE_REL = 0.02
"""Two numbers closer than this fraction of the larger are a tie (ours)."""
TF_VALUES = (0.05, 0.1, 0.2, 0.4)
"""The T_f sweep of (d) (ours: the paper's Fig. 6 values are not in the text)."""
DELAY_ERRORS = (-0.2, -0.1, 0.0, 0.1, 0.2)
"""The delay uncertainties of (e) (ours: the percentages of Fig. 7 are not in the text)."""
MARGIN_TOLD_DELAY = 0.1
"""The delay (s) the PID and the proposed controller are told in the margin table (Fig. 4's h)."""
MARGIN_MAX_STEPS = 100
"""Upper end of the margin search (periods: 1 s)."""
HOVER_RMS_PAPER_DEG = {"roll": 0.6, "pitch": 0.7}
"""Paper 002, Sec. IV-D: roll and pitch RMS in the real hover flight (deg)."""

CONTROLLERS: dict[str, Callable] = {"paper": PredictorUDE, "ude": OriginalUDE, "pid": DelayPID, "satpd": SaturatedPD}
LABELS = {"paper": "proposed (predictor + UDE)", "ude": "original UDE", "pid": "PID [37]", "satpd": "bounded PD [38]"}


# ----------------------------------------------------------------------------------------------------------
# running


def simulate(scenario: DelayScenario, factory: Callable, seeds: tuple[int, ...] = (SEED,),
             **controller_kwargs: Any) -> dict[str, Any]:
    """Run one controller on ``len(seeds)`` copies of ``scenario`` (one batch); copy i seeded like
    ``env.reset(seed=seeds[i])``. Returns time (K+1,), output, reference, error (C, K+1, m), input (C, K, m),
    terminated step per copy (or -1)."""
    n = len(seeds)
    batch = DelayBatch(scenario, n, DEFAULT_REWARD)
    batch.reset([seeding.np_random(s)[0] for s in seeds], list(range(n)))
    ctrl = factory(batch.spec, n, **controller_kwargs)
    ctrl.reset(seed=seeds[0])
    K, m = scenario.num_steps, scenario.channels
    out = np.full((n, K + 1, m), np.nan)
    ref = np.zeros((n, K + 1, m))
    u = np.zeros((n, K, m))
    info = batch.truth()
    out[:, 0], ref[:, 0] = info["output"], info["reference"]
    ended = np.full(n, -1)
    with np.errstate(all="ignore"):
        for k in range(K):
            cmd = ctrl.act(batch.measurement())
            _, code, _, info = batch.step(cmd)
            alive = ended < 0
            out[alive, k + 1] = info["output"][alive]
            ref[:, k + 1] = info["reference"]
            u[alive, k] = info["applied_input"][alive]
            ended[alive & (code > 0)] = k + 1
            if np.all(ended >= 0):
                break
    t = np.arange(K + 1) * scenario.control_period
    return {"time": t, "output": out, "reference": ref, "error": out - ref, "input": u, "ended": ended}


def stable(run: dict[str, Any], band: float, copy: int = 0, channel: int = 0) -> bool:
    """Bounded (not terminated) and settled: |e| < ``band`` over the last :data:`SETTLE_WINDOW` s."""
    if run["ended"][copy] >= 0:
        return False
    t, e = run["time"], run["error"][copy, :, channel]
    return bool(np.max(np.abs(e[t >= t[-1] - SETTLE_WINDOW])) < band)


def decaying(run: dict[str, Any], band: float, copy: int = 0, channel: int = 0) -> bool:
    """Bounded and not growing: not terminated, and over the last :data:`SETTLE_WINDOW` s either |e| < ``band``
    or its peak is below :data:`DECAY_RATIO` times the peak of the window before (a decaying oscillation)."""
    if run["ended"][copy] >= 0:
        return False
    t, e = run["time"], np.abs(run["error"][copy, :, channel])
    last = e[t >= t[-1] - SETTLE_WINDOW]
    before = e[(t >= t[-1] - 2 * SETTLE_WINDOW) & (t < t[-1] - SETTLE_WINDOW)]
    return bool(last.max() < band or last.max() < DECAY_RATIO * before.max())


def iae(run: dict[str, Any], copy: int = 0, channel: int = 0, t0: float = 0.0, t1: float = np.inf) -> float:
    """Integral of |e| (rad s) over [t0, t1); inf for a terminated copy."""
    if run["ended"][copy] >= 0:
        return float("inf")
    t, e = run["time"], run["error"][copy, :, channel]
    keep = (t >= t0) & (t < t1)
    return float(np.sum(np.abs(e[keep])) * (t[1] - t[0]))


def siso(h: float, told: float | None = None, tf: float = 0.1, load: bool = True, gust: Any = None,
         duration: float | None = None) -> DelayScenario:
    """The ``siso`` scenario with plant input delay ``h`` (s), told ``told`` (default h), T_f, load on/off."""
    base = get_scenario("siso")
    return dataclasses.replace(
        base, name=f"siso-h{h:g}", delay=TimeDelay(input=h, model_input=told if told is not None else h),
        filter_time=(tf,), load=base.load if load else None, gust=gust,
        duration=base.duration if duration is None else duration,
    )


# ----------------------------------------------------------------------------------------------------------
# the experiments


def _stab(v: bool) -> str:
    return "stable" if v else "not stable"


def compute() -> dict[str, Any]:
    base = get_scenario("siso")
    step = float(base.reference.scale()[0])
    t_step = float(base.reference.time)
    t_load = float(base.load.time)
    band, match_band = SETTLE_FRAC * step, MATCH_FRAC * step
    res: dict[str, Any] = {"setup": {
        "b": base.plant.b, "omega_c_rad_s": base.omega_c[0], "control_period_s": base.control_period,
        "step_rad": step, "step_time_s": t_step, "load_rad_s2": float(base.load.amplitude[0]), "load_time_s": t_load,
        "settle_band_rad": band, "match_band_rad": match_band, "settle_window_s": SETTLE_WINDOW,
    }, "claims": {}, "runs": {}}

    def match_error(run: dict[str, Any], sc: DelayScenario) -> float:
        """max |y - y_m| before the load step (rad)."""
        if run["ended"][0] >= 0:
            return float("inf")
        d1 = int(round(sc.delay.input / sc.control_period))
        ym = reference_model_response(run["reference"][0, :, 0], sc.omega_c[0], sc.control_period, d1)
        keep = run["time"] < t_load
        return float(np.max(np.abs(run["output"][0, keep, 0] - ym[keep])))

    # (a) h = 70 ms: original UDE vs proposed
    sc = siso(0.07)
    runs = {k: simulate(sc, CONTROLLERS[k]) for k in ("paper", "ude")}
    a = {k: {"stable": stable(r, band), "match_error_rad": match_error(r, sc), "iae_rad_s": iae(r),
             "terminated_at_s": float(r["ended"][0] * sc.control_period) if r["ended"][0] >= 0 else None}
         for k, r in runs.items()}
    res["a"], res["runs"]["a"] = a, runs
    res["claims"]["a"] = [
        claim("h = 70 ms: proposed stable", "stable", _stab(a["paper"]["stable"]), a["paper"]["stable"]),
        claim(f"proposed matches the reference model (max |y - y_m| < {match_band:g} rad before the load)",
               "matches", f"{a['paper']['match_error_rad']:.4f} rad", a["paper"]["match_error_rad"] < match_band),
        claim("original UDE not stable", "unstable (Fig. 3, Fig. 11)",
               _stab(a["ude"]["stable"]) + (f", ended at {a['ude']['terminated_at_s']:.2f} s"
                                            if a["ude"]["terminated_at_s"] is not None else ""),
               not a["ude"]["stable"]),
    ]

    # (b) h = 100 ms: proposed vs PID
    sc = siso(0.1)
    runs = {k: simulate(sc, CONTROLLERS[k]) for k in ("paper", "pid")}

    def step_metrics(r: dict[str, Any]) -> dict[str, Any]:
        t, e = r["time"], r["error"][0, :, 0]
        pre = t < t_load
        return {
            "stable": stable(r, band),
            "iae_rad_s": iae(r),
            "iae_tracking_rad_s": iae(r, t1=t_load),
            "iae_load_rad_s": iae(r, t0=t_load),
            "overshoot_pct": 100.0 * metrics.overshoot(t[pre], e[pre], step, band=band, t0=t_step),
            "settling_s": metrics.settling_time(t[pre], e[pre], band=band, t0=t_step),
            "load_peak_rad": float(np.max(np.abs(e[t >= t_load]))) if r["ended"][0] < 0 else float("inf"),
        }

    b = {k: step_metrics(r) for k, r in runs.items()}
    res["b"], res["runs"]["b"] = b, runs
    res["claims"]["b"] = [
        claim("h = 100 ms: proposed outperforms PID (IAE over the run)", "proposed better (Fig. 4)",
               f"{b['paper']['iae_rad_s']:.4f} vs {b['pid']['iae_rad_s']:.4f} rad s",
               lower(b["paper"]["iae_rad_s"], b["pid"]["iae_rad_s"], TIE_REL)),
        claim("proposed settles faster after the step", "-",
               f"{b['paper']['settling_s']:.2f} vs {b['pid']['settling_s']:.2f} s",
               lower(b["paper"]["settling_s"], b["pid"]["settling_s"], TIE_REL)),
        claim("proposed rejects the load step with a smaller peak", "-",
               f"{b['paper']['load_peak_rad']:.4f} vs {b['pid']['load_peak_rad']:.4f} rad",
               lower(b["paper"]["load_peak_rad"], b["pid"]["load_peak_rad"], TIE_REL)),
    ]

    # (c) +50 % delay error: plant 150 ms, told 100 ms
    sc = siso(0.15, told=0.1, duration=20.0)
    runs = {k: simulate(sc, CONTROLLERS[k]) for k in ("paper", "pid")}

    def tail_amplitude(r: dict[str, Any], t0: float, t1: float) -> float:
        t = r["time"]
        keep = (t >= t0) & (t < t1)
        return float(np.nanmax(np.abs(r["error"][0, keep, 0])))

    c = {k: {"stable": decaying(r, band), "settled": stable(r, band),
             "previous_window_max_rad": tail_amplitude(r, sc.duration - 2 * SETTLE_WINDOW, sc.duration - SETTLE_WINDOW),
             "final_window_max_rad": tail_amplitude(r, sc.duration - SETTLE_WINDOW, 1e9),
             "terminated_at_s": float(r["ended"][0] * sc.control_period) if r["ended"][0] >= 0 else None,
             "iae_rad_s": iae(r)} for k, r in runs.items()}
    res["c"], res["runs"]["c"] = c, runs
    res["claims"]["c"] = [
        claim("+50 % delay error: PID unstable", "unstable (Fig. 5)",
               _stab(c["pid"]["stable"]) + f", last {SETTLE_WINDOW:g} s max |e| {c['pid']['final_window_max_rad']:.4f} rad",
               not c["pid"]["stable"]),
        claim("+50 % delay error: proposed stable", "stable (Fig. 5)",
               _stab(c["paper"]["stable"]) + f", last {SETTLE_WINDOW:g} s max |e| {c['paper']['final_window_max_rad']:.4f} rad",
               c["paper"]["stable"]),
    ]

    # (d) T_f sweep with wind between 2 s and 5 s
    wind = dataclasses.replace(SISO_GUST, t_on=2.0, t_off=5.0)
    d: dict[str, Any] = {}
    runs_d = {}
    for tf in TF_VALUES:
        r = simulate(siso(0.1, tf=tf, load=False, gust=wind, duration=8.0), PredictorUDE, seeds=WIND_SEEDS)
        t = r["time"]
        track = (t >= t_step) & (t < 2.0)
        windy = (t >= 2.0) & (t < 6.0)
        err = r["error"][:, :, 0]
        d[f"{tf:g}"] = {
            "stable_all": all(stable(r, band, copy=i) for i in range(len(WIND_SEEDS))),
            "tracking_rms_rad": float(np.sqrt(np.mean(err[:, track] ** 2))),
            "wind_rms_rad": float(np.sqrt(np.mean(err[:, windy] ** 2))),
        }
        runs_d[tf] = r
    res["d"], res["runs"]["d"] = d, runs_d
    wind_rms = [d[f"{tf:g}"]["wind_rms_rad"] for tf in TF_VALUES]
    track_rms = [d[f"{tf:g}"]["tracking_rms_rad"] for tf in TF_VALUES]
    spread = (max(track_rms) - min(track_rms)) / max(track_rms)
    res["claims"]["d"] = [
        claim("smaller T_f -> better wind rejection (RMS 2-6 s, mean of 3 seeds)", "the lower T_f, the better",
               ", ".join(f"T_f={tf:g}: {v:.4f}" for tf, v in zip(TF_VALUES, wind_rms)) + " rad",
               all(lower(x, y, TIE_REL) for x, y in zip(wind_rms, wind_rms[1:]))),
        claim("T_f does not affect reference tracking (RMS 0.5-2 s within 5 %)", "unaffected",
               f"spread {100 * spread:.2f} % ({min(track_rms):.4f}-{max(track_rms):.4f} rad)", spread < 0.05),
    ]

    # (e) delay uncertainty around 200 ms
    e_res = {}
    runs_e = {}
    for delta in DELAY_ERRORS:
        h = round(0.2 * (1 + delta), 6)
        r = simulate(siso(h, told=0.2, duration=15.0), PredictorUDE)
        e_res[f"{100 * delta:+.0f}%"] = {"plant_delay_s": h, "stable": stable(r, band), "iae_rad_s": iae(r),
                                          "overshoot_pct": 100.0 * metrics.overshoot(
                                              r["time"][r["time"] < t_load], r["error"][0, r["time"] < t_load, 0],
                                              step, band=band, t0=t_step) if r["ended"][0] < 0 else float("inf")}
        runs_e[delta] = r
    res["e"], res["runs"]["e"] = e_res, runs_e
    all_stable = all(v["stable"] for v in e_res.values())
    res["claims"]["e"] = [
        claim("h = 200 ms, delay error -20 %..+20 %: proposed stays stable", "robust (Fig. 7)",
               ", ".join(f"{k}: {'ok' if v['stable'] else 'NOT stable'}" for k, v in e_res.items()), all_stable),
    ]

    # (f) MIMO hover: proposed vs bounded PD
    hover = get_scenario("paper-hover")
    runs = {k: simulate(hover, CONTROLLERS[k]) for k in ("paper", "satpd")}
    f: dict[str, Any] = {}
    for k, r in runs.items():
        t, e = r["time"], r["error"][0]
        keep = t >= hover.steady_state_from
        ok = r["ended"][0] < 0
        rms = np.sqrt(np.nanmean(e[keep] ** 2, axis=0)) if ok else np.full(4, np.inf)
        f[k] = {"terminated": not ok, "rms_roll_deg": float(np.rad2deg(rms[0])), "rms_pitch_deg": float(np.rad2deg(rms[1])),
                "rms_yaw_deg": float(np.rad2deg(rms[2])), "rms_z_m": float(rms[3])}
    res["f"], res["runs"]["f"] = f, runs
    p, s = f["paper"], f["satpd"]
    res["claims"]["f"] = [
        claim("hover (h = 150 ms): proposed keeps roll and pitch closer to zero than the bounded PD",
               "proposed satisfactory, bounded PD poor (Fig. 8)",
               f"roll {p['rms_roll_deg']:.2f} vs {s['rms_roll_deg']:.2f}, pitch {p['rms_pitch_deg']:.2f} vs "
               f"{s['rms_pitch_deg']:.2f} deg RMS",
               lower(p["rms_roll_deg"], s["rms_roll_deg"], TIE_REL) and lower(p["rms_pitch_deg"], s["rms_pitch_deg"], TIE_REL)),
        claim("proposed tracks the square yaw reference better", "satisfactory vs very slow",
               f"yaw RMS error {p['rms_yaw_deg']:.2f} vs {s['rms_yaw_deg']:.2f} deg",
               lower(p["rms_yaw_deg"], s["rms_yaw_deg"], TIE_REL)),
    ]

    # delay margin by bisection over whole control periods
    margin_sc = lambda steps: siso(steps * base.control_period, told=MARGIN_TOLD_DELAY, load=False)  # noqa: E731
    margins: dict[str, Any] = {}
    for k in CONTROLLERS:
        ok = lambda steps: stable(simulate(margin_sc(steps), CONTROLLERS[k]), band)  # noqa: E731
        margins[k] = _bisect(ok, 0, MARGIN_MAX_STEPS, base.control_period)
    res["margin"] = margins
    res["claims"]["margin"] = [
        claim("the predictor enlarges the delay margin of the UDE", "original UDE: drastically reduced margin",
               f"{_margin_text(margins['paper'])} vs {_margin_text(margins['ude'])}",
               lower(-_margin_value(margins["paper"]), -_margin_value(margins["ude"]), TIE_REL)),
        claim("proposed tolerates a larger plant delay than the PID (both told 100 ms)", "-",
               f"{_margin_text(margins['paper'])} vs {_margin_text(margins['pid'])}",
               lower(-_margin_value(margins["paper"]), -_margin_value(margins["pid"]), TIE_REL)),
    ]

    # hover RMS of roll and pitch
    rms: dict[str, Any] = {}
    for name in ("paper-hover", "flight"):
        sc = get_scenario(name)
        r = simulate(sc, PredictorUDE) if name == "flight" else res["runs"]["f"]["paper"]
        t, e = r["time"], r["error"][0]
        keep = t >= sc.steady_state_from
        v = np.rad2deg(np.sqrt(np.mean(e[keep, :2] ** 2, axis=0)))
        rms[name] = {"roll_deg": float(v[0]), "pitch_deg": float(v[1]), "terminated": bool(r["ended"][0] >= 0)}
        if name == "flight":
            res["runs"]["flight"] = r
    res["hover_rms"] = rms
    fl = rms["flight"]
    fl["gust_std_for_paper_rms_rad_s2"] = float(
        GUST_ACCELERATION[0] * np.mean([HOVER_RMS_PAPER_DEG["roll"] / fl["roll_deg"], HOVER_RMS_PAPER_DEG["pitch"] / fl["pitch_deg"]]))
    res["claims"]["hover"] = [
        claim("roll/pitch kept very close to zero in hover (flight scenario, RMS < 1 deg, our threshold)",
               "0.6 / 0.7 deg RMS (real flight)", f"{fl['roll_deg']:.2f} / {fl['pitch_deg']:.2f} deg",
               fl["roll_deg"] < 1.0 and fl["pitch_deg"] < 1.0 and not fl["terminated"]),
    ]
    return res


def _bisect(ok: Callable[[int], bool], lo: int, hi: int, dt: float) -> dict[str, Any]:
    """Largest n in [lo, hi] with ok(n), assuming ok is monotone (True up to a point): bisection."""
    evaluations = 0
    if not ok(lo):
        return {"margin_s": None, "note": f"not stable even at {lo * dt:g} s", "evaluations": 1}
    if ok(hi):
        return {"margin_s": hi * dt, "note": f">= {hi * dt:g} s (search bound)", "evaluations": 2}
    evaluations = 2
    while hi - lo > 1:
        mid = (lo + hi) // 2
        evaluations += 1
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return {"margin_s": round(lo * dt, 9), "note": "", "evaluations": evaluations}


def _margin_value(m: dict[str, Any]) -> float:
    return -1.0 if m["margin_s"] is None else float(m["margin_s"])


def _margin_text(m: dict[str, Any]) -> str:
    if m["margin_s"] is None:
        return "none"
    return f"{1000 * m['margin_s']:.0f} ms" + (" (bound)" if m["note"] else "")


# ----------------------------------------------------------------------------------------------------------
# formatting


def _yn(v: bool) -> str:
    return "yes" if v else "no"


def tables(res: dict[str, Any]) -> list[Table]:
    a, b, c, d, e, f = (res[k] for k in "abcdef")
    out = [
        Table("(a) Fig. 3: h = 70 ms, T_f = 0.1 s", ["controller", "stable", "max |y - y_m| (rad)", "IAE (rad s)"],
              [[LABELS[k], _yn(v["stable"]), f"{v['match_error_rad']:.4f}", f"{v['iae_rad_s']:.4f}"] for k, v in a.items()]),
        claims_table("(a) claims", res["claims"]["a"]),
        Table("(b) Fig. 4: h = 100 ms", ["controller", "stable", "IAE", "IAE step", "IAE load", "overshoot %",
                                        "settling s", "load peak rad"],
              [[LABELS[k], _yn(v["stable"]), f"{v['iae_rad_s']:.4f}", f"{v['iae_tracking_rad_s']:.4f}",
                f"{v['iae_load_rad_s']:.4f}", f"{v['overshoot_pct']:.1f}", f"{v['settling_s']:.2f}",
                f"{v['load_peak_rad']:.4f}"] for k, v in b.items()]),
        claims_table("(b) claims", res["claims"]["b"]),
        Table("(c) Fig. 5: plant h = 150 ms, controllers told 100 ms (+50 %), 20 s",
              ["controller", "stable (decaying)", "settled", "max |e| 16-18 s (rad)", "max |e| 18-20 s (rad)",
               "terminated at"],
              [[LABELS[k], _yn(v["stable"]), _yn(v["settled"]), f"{v['previous_window_max_rad']:.4f}",
                f"{v['final_window_max_rad']:.4f}",
                "-" if v["terminated_at_s"] is None else f"{v['terminated_at_s']:.2f} s"] for k, v in c.items()]),
        claims_table("(c) claims", res["claims"]["c"]),
        Table("(d) Fig. 6: T_f sweep, wind 2-5 s, h = 100 ms, 3 seeds", ["T_f (s)", "settled by 8 s (all seeds)",
                                                                     "tracking RMS 0.5-2 s (rad)", "wind RMS 2-6 s (rad)"],
              [[k, _yn(v["stable_all"]), f"{v['tracking_rms_rad']:.5f}", f"{v['wind_rms_rad']:.5f}"] for k, v in d.items()]),
        claims_table("(d) claims", res["claims"]["d"]),
        Table("(e) Fig. 7: plant delay around the told h = 200 ms (proposed)", ["delay error", "plant h (ms)", "stable",
                                                                               "overshoot %", "IAE (rad s)"],
              [[k, f"{1000 * v['plant_delay_s']:.0f}", _yn(v["stable"]), f"{v['overshoot_pct']:.1f}",
                f"{v['iae_rad_s']:.4f}"] for k, v in e.items()]),
        claims_table("(e) claims", res["claims"]["e"]),
        Table("(f) Fig. 8: MIMO hover, h = 150 ms, T_f = 0.1 s, omega_c = 5 rad/s, gusts (RMS over t >= 2 s)",
              ["controller", "roll deg", "pitch deg", "yaw deg", "z m", "terminated"],
              [[LABELS[k], f"{v['rms_roll_deg']:.3f}", f"{v['rms_pitch_deg']:.3f}", f"{v['rms_yaw_deg']:.3f}",
                f"{v['rms_z_m']:.4f}", _yn(v["terminated"])] for k, v in f.items()]),
        claims_table("(f) claims", res["claims"]["f"]),
        Table(f"Delay margin (ours): largest plant delay that stays bounded and settles (siso, no load; PID and "
              f"proposed told {1000 * MARGIN_TOLD_DELAY:.0f} ms; bisection over 10 ms periods)",
              ["controller", "delay margin", "evaluations"],
              [[LABELS[k], _margin_text(v), str(v["evaluations"])] for k, v in res["margin"].items()]),
        claims_table("Delay-margin claims", res["claims"]["margin"]),
        Table("Hover RMS of roll and pitch (proposed; t >= 2 s)", ["scenario", "roll deg", "pitch deg", "paper"],
              [[k, f"{v['roll_deg']:.3f}", f"{v['pitch_deg']:.3f}",
                "0.6 / 0.7 deg (real flight)" if k == "flight" else "(Fig. 8: no number)"]
               for k, v in res["hover_rms"].items()]),
        claims_table("Hover claim", res["claims"]["hover"]),
        Table("Note on the hover RMS", ["", ""], [[
            "gust std (ours)", f"{GUST_ACCELERATION[0]:g} rad/s^2"], [
            "gust std that would give the paper's flight RMS (linear scaling)",
            f"{res['hover_rms']['flight']['gust_std_for_paper_rms_rad_s2']:.2f} rad/s^2"]],
            notes=["The RMS is set by our gust intensity, which the paper does not give; the flight scenario uses "
                   "Table I's slow filter (T_f = 0.6 s), so its gust rejection is weaker than paper-hover's."]),
    ]
    return out


def _setup_lines(res: dict[str, Any]) -> list[str]:
    s = res["setup"]
    return [
        f"siso: b = {s['b']:.1f} rad/s^2 per N m (ours), omega_c = {s['omega_c_rad_s']:g} rad/s (ours), "
        f"Ts = {1000 * s['control_period_s']:g} ms (paper), {s['step_rad']:g} rad step at {s['step_time_s']:g} s and "
        f"{s['load_rad_s2']:g} rad/s^2 load at {s['load_time_s']:g} s (ours)",
        f"stable = not terminated and |e| < {s['settle_band_rad']:g} rad over the last {s['settle_window_s']:g} s; "
        f"reference-model match band {s['match_band_rad']:g} rad (ours)",
        "PID gain Kc = 0.12/(b h^2) (RECOVERED.md 4.3 reading of the garbled formula); wind = 1/(0.2 s + 1) "
        "filtered white noise, 1 rad/s^2 std (ours)",
    ]


def text_report(res: dict[str, Any]) -> str:
    """The plain-text report (what goes to stdout)."""
    return text_section(f"Paper 002: {TITLE}", _setup_lines(res), tables(res))


DISCUSSION = """
### Where ours differs from the paper, and why we think so

- **(c) "PID unstable at +50 % delay error" fails.** Our PID is the rule of [37] with the gain
  Kc = 0.12/(b h^2) that RECOVERED.md rebuilt from the garbled OCR formula. Discretised at Ts = 10 ms, this
  PID still has some phase margin at +50 %: it goes unstable only at a larger delay error (around +60 %;
  the PID row of the delay-margin table, told 100 ms, gives the exact limit), and RECOVERED.md's own check
  of that gain already found it only marginal (slowly decaying) at +50 %. The paper's Fig. 5 presumably
  came from a somewhat different gain or implementation; with the rebuilt gain the +50 % case is stable.
- **Delay margin of the proposed controller vs the PID.** The predictor + UDE's tolerance of a delay
  error depends on the reference-model bandwidth omega_c: a faster model leaves less phase to spare. The
  paper does not print omega_c for its SISO runs; we use 5 rad/s (the MIMO value). A smaller omega_c
  enlarges the proposed controller's margin, so whether it beats the PID's margin is our choice of
  omega_c as much as a property of the method.
- **Hover RMS.** The roll and pitch RMS in hover are set by the gust intensity, which the paper does not
  give (ours: filtered white noise of 1 rad/s^2 std, our choice). The RMS scales about linearly with it;
  the "Note on the hover RMS" table gives the intensity that would match the paper's 0.6 / 0.7 deg, about
  five times weaker than ours. The paper's numbers come from a real flight, whose disturbances we cannot
  know.
- **(f) The bounded PD of [38] oscillates** in a sustained way in our MIMO hover (figure `002_f.png`)
  instead of showing the paper's "very slow convergence": it has no delay compensation, and against the
  150 ms input delay our implementation of it ends in a sustained oscillation rather than a slow approach.
  The claim's direction (proposed much better than the bounded PD) holds either way.
- **Quadrotor inertias.** The paper gives none for its MIMO simulation; `paper-hover` uses the OS4
  quadrotor's (Bouabdallah & Siegwart, ICRA 2005), quoted from memory, so they are to be checked against
  that paper before anyone cites them.
- **Flight scenario period.** Table I's 25 ms input delay is not a whole number of the SISO runs' 10 ms
  periods, so the `flight` scenario runs at the flight controller's own Ts = 2.5 ms (paper, Sec. IV-D:
  400 Hz on board), where 25 ms is ten periods.
"""


def markdown_report(res: dict[str, Any]) -> str:
    """The Markdown section that docs/REPRODUCTION.md includes."""
    intro = ["Regenerate with `uavgym reproduce 002 --markdown FILE [--json FILE] [--plot DIR]`."]
    return markdown_section(f"Paper 002: {TITLE}", intro, _setup_lines(res), tables(res), DISCUSSION)


def json_report(res: dict[str, Any]) -> dict[str, Any]:
    return results_json(PAPER, TITLE, res)


def plot(res: dict[str, Any], plot_dir: str | os.PathLike[str]) -> list[str]:
    """PNGs of (a)-(f) (angles in rad, time in s); matplotlib imported here (Agg)."""
    figures = FigureWriter(plot_dir, dpi=100)
    plt, save = figures.plt, figures.save

    for key, title in (("a", "(a) h = 70 ms"), ("b", "(b) h = 100 ms"), ("c", "(c) +50 % delay error")):
        fig, ax = plt.subplots(figsize=(8, 4))
        for k, r in res["runs"][key].items():
            ax.plot(r["time"], r["output"][0, :, 0], label=LABELS[k])
        r0 = next(iter(res["runs"][key].values()))
        ax.plot(r0["time"], r0["reference"][0, :, 0], "k--", lw=1, label="reference")
        ax.set_ylim(-0.2, 0.6)
        ax.set(xlabel="time (s)", ylabel="y (rad)", title=title)
        ax.legend()
        ax.grid(alpha=0.3)
        save(fig, f"002_{key}.png")
    fig, ax = plt.subplots(figsize=(8, 4))
    for tf, r in res["runs"]["d"].items():
        ax.plot(r["time"], r["output"][0, :, 0], label=f"T_f = {tf:g} s")
    ax.axvspan(2, 5, color="0.9")
    ax.set(xlabel="time (s)", ylabel="y (rad)", title="(d) T_f sweep, wind 2-5 s (seed 0)")
    ax.legend()
    save(fig, "002_d.png")
    fig, ax = plt.subplots(figsize=(8, 4))
    for delta, r in res["runs"]["e"].items():
        ax.plot(r["time"], r["output"][0, :, 0], label=f"{100 * delta:+.0f} %")
    ax.set(xlabel="time (s)", ylabel="y (rad)", title="(e) delay uncertainty around 200 ms")
    ax.legend()
    save(fig, "002_e.png")
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, r in res["runs"]["f"].items():
        for i, name in enumerate(("roll", "pitch", "yaw")):
            axes[i].plot(r["time"], r["output"][0, :, i], label=LABELS[k])
            axes[i].set_ylabel(f"{name} (rad)")
    r0 = res["runs"]["f"]["paper"]
    axes[2].plot(r0["time"], r0["reference"][0, :, 2], "k--", lw=1, label="reference")
    axes[0].legend()
    axes[-1].set_xlabel("time (s)")
    save(fig, "002_f.png")
    return figures.written


def run(json_path: str | os.PathLike[str] | None = None, plot_dir: str | os.PathLike[str] | None = None,
        markdown_path: str | os.PathLike[str] | None = None) -> int:
    """Run paper 002's reproduction, print the tables, write the requested files; return 0."""
    return run_paper(compute, text_report, json_report, markdown_report, plot, json_path=json_path,
                     plot_dir=plot_dir, markdown_path=markdown_path)
