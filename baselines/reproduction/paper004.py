"""Reproduction of paper 004: CFO + finite-time energy-based anti-swing control of a quadrotor slung load.

Paper: Yu, Li, Yan, Fang, Zhang, Cheng, "Robust finite-time anti-swing control for quadrotor slung-load
system based on compensation function observer", PLOS ONE 2026 (seed ``004_0eec8576313fab8b.txt``;
RECOVERED.md section 1). The paper reports figures only (Figs. 3-11), no numbers; each of its statements
is checked below against numbers of ours. Controllers (:mod:`baselines.slung_load`): ``paper`` = CFO (G1) +
finite-time energy anti-swing law, ``eso`` = the same with a linear ESO, ``nf`` = without the finite-time
powers, ``wa`` = without the anti-swing term, ``wdo`` = without disturbance compensation, ``pid`` =
position PID + swing PID.

Experiments, all on ``uavgym/SlungLoad-v0`` with seed :data:`SEED` unless said (scenario ``paper``:
set point [1, 1, 1] m, initial swing (0.2, -0.15) rad, sinusoidal force disturbance; values ours):

- (a) Figs. 3-4, anti-swing: ``paper`` vs ``wa`` vs ``pid``: peak swing angle (largest cable angle from
  the vertical, whole run), swing overshoot (the largest swing past zero after the first zero crossing,
  :func:`uavgym.metrics.overshoot` per angle, in deg), swing settling time (|alpha|, |beta| < 0.5 deg),
  residual swing energy (mean over t >= 10 s).
- (b) Fig. 5, disturbance rejection: ``paper`` vs ``wdo``: position RMS over t >= 10 s.
- (c) Figs. 7-8, CFO vs ESO: disturbance-estimation error d_hat - d (force level, N): RMS over the run and
  over t >= 1 s, and the initial peak max |d_hat| over the first 1 s, with the observers started at the
  measured state (the default) and at zero (the initial-state error that exposes peaking); the closed-loop
  position RMS with each.
- (d) Fig. 9, finite-time vs NF (and PID): position settling time into 2 cm and into 5 mm, swing settling,
  position RMS over t >= 10 s; for the shipped tuning and for two others (:data:`TUNINGS`), each beside NF
  (r = 1).
- (e) Fig. 10, CFO gain groups G1/G2/G3: estimation RMS, convergence time of ||d_hat - d|| into
  :data:`ESTIMATE_BAND`, overshoot of the estimate (the largest estimation error past zero after its first
  zero crossing, over the disturbance amplitude).
- (f) "stable convergence within 5 s", and Remark 2 (the energy function decreases).
- (g) ours: every controller on ``track`` (a circle) and on ``randomized`` (:data:`RANDOM_SEEDS`).

A claim "A lower than B" passes only when they differ by more than :data:`TIE_REL` of the larger. Every run
uses the env's batch (:class:`uavgym.envs.slung_load.SlungLoadBatch`, the code the env steps), so several
seeds run as one batch, and the env's own ``episode_metrics``.
"""

from __future__ import annotations

import math
import os
from typing import Any, Callable

import numpy as np
from gymnasium.utils import seeding

from baselines.reproduction.report import (
    FigureWriter, Table, claim, claims_table, lower, markdown_section, regenerate_intro, results_json, run_paper,
    seconds, text_section,
)
from baselines.slung_load import (
    CFO_GROUPS, ESO_BANDWIDTH, CFOAntiSwing, ESOAntiSwing, NFAntiSwing, SwingPID, WAAntiSwing, WDOAntiSwing,
)
from uavgym import metrics
from uavgym.envs.slung_load import DEFAULT_REWARD, POSITION_BAND, SWING_BAND, SlungLoadBatch, SlungLoadEnv
from uavgym.scenarios.slung_load import SlungLoadScenario, get_scenario

PAPER = "004"
TITLE = "Robust finite-time anti-swing control for quadrotor slung-load system based on compensation function observer"
SEED = 0
RANDOM_SEEDS = tuple(range(8))
"""Seeds of the ``randomized`` runs (ours)."""
TIE_REL = 0.02
"""Two numbers closer than this fraction of the larger are a tie (ours)."""
FINE_BAND = 0.005
"""The second, tighter position band (m) of (d) (ours)."""
ESTIMATE_BAND = 0.05
"""Band (N, norm of d_hat - d) of the estimate's convergence time in (e) (ours: 10 % of the amplitude)."""
PEAK_WINDOW = 1.0
"""The first seconds (s) in which an observer's initial peak is measured (ours)."""
CLAIMED_CONVERGENCE_S = 5.0
ABOUT = 1.1
"""'within about 5 s' passes up to ABOUT x 5 s (ours)."""

CONTROLLERS: dict[str, Callable] = {
    "paper": CFOAntiSwing, "eso": ESOAntiSwing, "nf": NFAntiSwing, "wa": WAAntiSwing, "wdo": WDOAntiSwing,
    "pid": SwingPID,
}
LABELS = {"paper": "PF (CFO + finite-time energy)", "eso": "ESO-based", "nf": "NF (r = 1)", "wa": "WA (no anti-swing)",
          "wdo": "WDO (no compensation)", "pid": "PID"}

TUNINGS: dict[str, dict[str, Any]] = {
    "NF: r = 1": {"r": 1.0},
    "RECOVERED 1.8: r = 0.9, gains at 1 m": {"e_ref": 1.0},
    "shipped: r = 0.9, gains at 0.05 m": {},
    "r = 0.9, velocity power 2r/(1+r), gains at 0.05 m": {"velocity_power": 2 * 0.9 / 1.9},
    "r = 0.7, gains at 0.1 m": {"r": 0.7, "e_ref": 0.1},
}
"""Finite-time tunings compared with NF in (d); the NF law has the same K_p, K_d (2 N/m, 3 N s/m)."""


# ----------------------------------------------------------------------------------------------------------
# running


def simulate(scenario: SlungLoadScenario, factory: Callable, seeds: tuple[int, ...] = (SEED,),
             **controller_kwargs: Any) -> list[dict[str, Any]]:
    """Run one controller on ``len(seeds)`` copies of ``scenario`` (one batch; copy i seeded like
    ``env.reset(seed=seeds[i])``). Returns one trajectory per copy in the layout of
    :func:`uavgym.rollout.rollout` (the truth keys with the reset sample first; ``applied_input``,
    ``saturated``, ``estimate`` and ``estimate_time`` when the controller has an observer, ``termination``),
    plus ``energy`` (the controller's energy function, when it has one). A copy is cut at its termination."""
    n = len(seeds)
    batch = SlungLoadBatch(scenario, n, DEFAULT_REWARD)
    batch.reset([seeding.np_random(s)[0] for s in seeds], list(range(n)))
    ctrl = factory(batch.spec, n, **controller_kwargs)
    ctrl.reset(seed=seeds[0])
    K = scenario.num_steps
    truth = batch.truth()
    samples = {k: [v] for k, v in truth.items()}
    steps = {k: [] for k in ("applied_input", "saturated", "estimate", "energy")}
    ended = np.full(n, -1)
    reasons: list[str | None] = [None] * n
    for k in range(K):
        m = batch.measurement()
        u = ctrl.act(m)
        if hasattr(ctrl, "observer") and ctrl.observer is not None:
            steps["estimate"].append(ctrl.disturbance_estimate.copy())
        if hasattr(ctrl, "energy"):
            steps["energy"].append(ctrl.energy.copy())
        _, code, _, info = batch.step(u)
        for key in samples:
            samples[key].append(info[key])
        steps["applied_input"].append(info["applied_input"])
        steps["saturated"].append(info["saturated"])
        for i in np.nonzero((code > 0) & (ended < 0))[0]:
            ended[i], reasons[i] = k + 1, SlungLoadEnv.termination_reasons[int(code[i])]
        if np.all(ended >= 0):
            break
    out = []
    for i in range(n):
        last = ended[i] if ended[i] >= 0 else len(samples["time"]) - 1
        tr = {key: np.stack([s[i] for s in v[: last + 1]]) for key, v in samples.items()}
        tr.update({key: np.stack([s[i] for s in v[:last]]) for key, v in steps.items() if v})
        if steps["estimate"]:
            tr["estimate_time"] = tr["time"][:-1]
        tr["termination"] = reasons[i]
        out.append(tr)
    return out


def run_metrics(scenario: SlungLoadScenario, tr: dict[str, Any]) -> dict[str, float]:
    """The env's episode metrics plus the swing overshoot (deg) and the 5 mm position settling time."""
    out = SlungLoadEnv(scenario).episode_metrics(tr)
    t, swing = tr["time"], tr["swing"]
    over = []
    for i in range(2):
        a0 = abs(float(swing[0, i]))
        over.append(metrics.overshoot(t, swing[:, i], 1.0, band=SWING_BAND) if a0 >= SWING_BAND else 0.0)
    out["swing_overshoot_deg"] = math.degrees(max(over))
    out["peak_swing_deg"] = math.degrees(out["peak_swing_rad"])
    out["position_settling_fine_s"] = metrics.settling_time(t, tr["tracking_error"], band=FINE_BAND)
    return out


def estimation_metrics(tr: dict[str, Any], amplitude: float) -> dict[str, float]:
    """Estimation-error numbers of one run (N, s): RMS over the run and over t >= 1 s, max |d_hat| in the
    first :data:`PEAK_WINDOW` s, the convergence time into :data:`ESTIMATE_BAND`, and the overshoot of
    the estimate (largest error past zero after its first crossing, over ``amplitude``, max of x, y, z)."""
    t = tr["estimate_time"]
    err = tr["estimate"] - tr["disturbance"][:-1]
    over = max(metrics.overshoot(t, err[:, i], amplitude, band=0.01 * amplitude) for i in range(3))
    return {
        "rms_N": metrics.rms(err) / math.sqrt(3.0),
        "rms_after_1s_N": metrics.rms(err[t >= 1.0]) / math.sqrt(3.0),
        "max_error_N": float(np.max(np.abs(err))),
        "initial_peak_N": float(np.max(np.abs(tr["estimate"][t < PEAK_WINDOW]))),
        "convergence_s": metrics.settling_time(t, np.linalg.norm(err, axis=1), band=ESTIMATE_BAND),
        "overshoot_pct": 100.0 * over,
    }


# ----------------------------------------------------------------------------------------------------------
# the experiments


def compute() -> dict[str, Any]:
    sc = get_scenario("paper")
    amp = float(max(sc.disturbance.amplitude))
    res: dict[str, Any] = {"setup": {
        "scenario": sc.name, "duration_s": sc.duration, "control_period_s": sc.control_period,
        "quad_mass_kg": sc.plant.quad_mass, "load_mass_kg": sc.plant.load_mass, "cable_length_m": sc.plant.cable_length,
        "initial_swing_rad": list(sc.initial_state[3:5]), "set_point_m": list(sc.reference.amplitude),
        "disturbance_amplitude_N": list(sc.disturbance.amplitude), "position_band_m": POSITION_BAND,
        "fine_band_m": FINE_BAND, "swing_band_deg": math.degrees(SWING_BAND), "tie_relative": TIE_REL,
        "eso_gains": [3 * ESO_BANDWIDTH, 3 * ESO_BANDWIDTH**2, ESO_BANDWIDTH**3], "cfo_groups": CFO_GROUPS,
    }, "claims": {}, "runs": {}}
    runs = {k: simulate(sc, f)[0] for k, f in CONTROLLERS.items()}
    res["runs"]["paper"] = runs
    m = {k: run_metrics(sc, r) for k, r in runs.items()}
    res["metrics"] = m

    # (a) anti-swing: PF vs WA vs PID
    p = m["paper"]
    res["claims"]["a"] = [
        claim("anti-swing: smaller peak swing than WA", "WA keeps swinging (Fig. 3)",
              f"{p['peak_swing_deg']:.2f} vs {m['wa']['peak_swing_deg']:.2f} deg",
              lower(p["peak_swing_deg"], m["wa"]["peak_swing_deg"], TIE_REL)),
        claim("anti-swing: faster swing settling than WA", "PF converges, WA does not (Fig. 3)",
              f"{seconds(p['swing_settling_s'])} vs {seconds(m['wa']['swing_settling_s'])} s",
              lower(p["swing_settling_s"], m["wa"]["swing_settling_s"], TIE_REL)),
        claim("anti-swing: smaller peak swing than PID (whole run)", "smaller overshoot (Fig. 4)",
              f"{p['peak_swing_deg']:.2f} vs {m['pid']['peak_swing_deg']:.2f} deg",
              lower(p["peak_swing_deg"], m["pid"]["peak_swing_deg"], TIE_REL)),
        claim("anti-swing: smaller swing overshoot than PID", "smaller overshoot (Fig. 4)",
              f"{p['swing_overshoot_deg']:.3f} vs {m['pid']['swing_overshoot_deg']:.3f} deg",
              lower(p["swing_overshoot_deg"], m["pid"]["swing_overshoot_deg"], TIE_REL)),
        claim("anti-swing: faster swing settling than PID", "faster convergence (Fig. 4)",
              f"{seconds(p['swing_settling_s'])} vs {seconds(m['pid']['swing_settling_s'])} s",
              lower(p["swing_settling_s"], m["pid"]["swing_settling_s"], TIE_REL)),
    ]

    # (b) disturbance rejection
    res["claims"]["b"] = [
        claim("without compensation (WDO) the disturbance degrades the tracking", "WDO off the reference (Fig. 5)",
              f"position RMS t >= {sc.steady_state_from:g} s: {p['steady_rms_m']:.4f} vs {m['wdo']['steady_rms_m']:.4f} m",
              lower(p["steady_rms_m"], m["wdo"]["steady_rms_m"], TIE_REL)),
    ]

    # (c) CFO vs ESO
    zero = {k: simulate(sc, f, observer_start="zero")[0] for k, f in (("paper", CFOAntiSwing), ("eso", ESOAntiSwing))}
    res["runs"]["zero_start"] = zero
    obs = {"measured": {k: estimation_metrics(runs[k], amp) for k in ("paper", "eso")},
           "zero": {k: estimation_metrics(zero[k], amp) for k in ("paper", "eso")}}
    obs["closed_loop_rms_m"] = {k: m[k]["steady_rms_m"] for k in ("paper", "eso")}
    res["observers"] = obs
    cm, em = obs["measured"]["paper"], obs["measured"]["eso"]
    cz, ez = obs["zero"]["paper"], obs["zero"]["eso"]
    res["claims"]["c"] = [
        claim("CFO estimates the disturbance more accurately than the ESO (RMS over the run)", "higher accuracy (Figs. 7-8)",
              f"{cm['rms_N']:.4f} vs {em['rms_N']:.4f} N", lower(cm["rms_N"], em["rms_N"], TIE_REL)),
        claim("... and after the first second", "higher accuracy", f"{cm['rms_after_1s_N']:.4f} vs {em['rms_after_1s_N']:.4f} N",
              lower(cm["rms_after_1s_N"], em["rms_after_1s_N"], TIE_REL)),
        claim(f"CFO converges faster (||d_hat - d|| < {ESTIMATE_BAND:g} N)", "faster convergence",
              f"{seconds(cm['convergence_s'])} vs {seconds(em['convergence_s'])} s",
              lower(cm["convergence_s"], em["convergence_s"], TIE_REL)),
        claim("ESO peaks initially, CFO does not (observers started at zero)", "ESO initial peaking",
              f"max |d_hat| in the first {PEAK_WINDOW:g} s: CFO {cz['initial_peak_N']:.2f}, ESO {ez['initial_peak_N']:.2f} N "
              f"(|d| <= {amp:g} N)", cz["initial_peak_N"] < 1.5 * amp < ez["initial_peak_N"]),
        claim("... with the observers started at the measured state", "ESO initial peaking",
              f"CFO {cm['initial_peak_N']:.2f}, ESO {em['initial_peak_N']:.2f} N",
              cm["initial_peak_N"] < 1.5 * amp < em["initial_peak_N"]),
        claim("CFO-based control tracks better (position RMS t >= 10 s)", "higher tracking accuracy",
              f"{m['paper']['steady_rms_m']:.4f} vs {m['eso']['steady_rms_m']:.4f} m",
              lower(m["paper"]["steady_rms_m"], m["eso"]["steady_rms_m"], TIE_REL)),
    ]

    # (d) finite-time vs NF: every tuning on paper, nominal (no disturbance) and randomized (median of seeds)
    nominal, rnd = get_scenario("nominal"), get_scenario("randomized")
    tunings = {}
    for label, kw in TUNINGS.items():
        t = run_metrics(sc, simulate(sc, CFOAntiSwing, **kw)[0])
        t["nominal_steady_rms_m"] = run_metrics(nominal, simulate(nominal, CFOAntiSwing, **kw)[0])["steady_rms_m"]
        rm = [run_metrics(rnd, r) for r in simulate(rnd, CFOAntiSwing, seeds=RANDOM_SEEDS, **kw)]
        for key in ("position_settling_s", "swing_settling_s"):
            t[f"randomized_median_{key}"] = float(np.median([v[key] for v in rm]))
        tunings[label] = t
    res["tunings"] = tunings
    nf = tunings["NF: r = 1"]
    shipped = tunings["shipped: r = 0.9, gains at 0.05 m"]

    def faster(key: str, what: str, paper: str = "faster convergence") -> dict[str, Any]:
        return claim(what, paper, f"{seconds(shipped[key])} vs {seconds(nf[key])} s", lower(shipped[key], nf[key], TIE_REL))

    res["claims"]["d"] = [
        faster("position_settling_s", "finite-time faster than NF: position into 2 cm", "faster (Fig. 9)"),
        faster("position_settling_fine_s", "... position into 5 mm"),
        faster("swing_settling_s", "... swing into 0.5 deg"),
        faster("randomized_median_position_settling_s", "... position into 2 cm, median over the randomized seeds"),
        faster("randomized_median_swing_settling_s", "... swing, median over the randomized seeds"),
        claim("... smaller error under the residual disturbance (position RMS t >= 10 s)", "-",
              f"{shipped['steady_rms_m']:.5f} vs {nf['steady_rms_m']:.5f} m", lower(shipped["steady_rms_m"], nf["steady_rms_m"], TIE_REL)),
        claim("... no chattering at rest (`nominal`: position RMS t >= 10 s within 2x NF's)", "-",
              f"{shipped['nominal_steady_rms_m']:.5f} vs {nf['nominal_steady_rms_m']:.5f} m",
              shipped["nominal_steady_rms_m"] <= 2.0 * nf["nominal_steady_rms_m"]),
        claim("finite-time faster than PID: position into 2 cm", "faster convergence (Fig. 9)",
              f"{seconds(shipped['position_settling_s'])} vs {seconds(m['pid']['position_settling_s'])} s",
              lower(shipped["position_settling_s"], m["pid"]["position_settling_s"], TIE_REL)),
    ]

    # (e) CFO gain groups
    groups = {g: simulate(sc, CFOAntiSwing, group=g)[0] for g in CFO_GROUPS}
    res["runs"]["groups"] = groups
    gm = {g: estimation_metrics(r, amp) for g, r in groups.items()}
    for g, r in groups.items():
        gm[g]["closed_loop_rms_m"] = run_metrics(sc, r)["steady_rms_m"]
    res["groups"] = gm
    res["claims"]["e"] = [
        claim("larger CFO gains track the disturbance better (RMS G1 < G2 < G3)", "better tracking (Fig. 10)",
              ", ".join(f"{g} {v['rms_N']:.4f}" for g, v in gm.items()) + " N",
              lower(gm["G1"]["rms_N"], gm["G2"]["rms_N"], TIE_REL) and lower(gm["G2"]["rms_N"], gm["G3"]["rms_N"], TIE_REL)),
        claim("... and converge faster", "faster convergence",
              ", ".join(f"{g} {seconds(v['convergence_s'])}" for g, v in gm.items()) + " s",
              lower(gm["G1"]["convergence_s"], gm["G2"]["convergence_s"], TIE_REL)
              and lower(gm["G2"]["convergence_s"], gm["G3"]["convergence_s"], TIE_REL)),
        claim("... at the cost of a higher overshoot (G1 > G2 > G3)", "higher overshoot",
              ", ".join(f"{g} {v['overshoot_pct']:.1f}" for g, v in gm.items()) + " %",
              lower(gm["G3"]["overshoot_pct"], gm["G2"]["overshoot_pct"], TIE_REL)
              and lower(gm["G2"]["overshoot_pct"], gm["G1"]["overshoot_pct"], TIE_REL)),
    ]

    # (f) convergence within about 5 s; Remark 2's decreasing energy function
    energy = runs["paper"]["energy"]
    rises = float(np.mean(np.diff(energy) > 1e-12))
    res["energy"] = {"initial_J": float(energy[0]), "max_J": float(np.max(energy)), "final_J": float(energy[-1]),
                     "fraction_of_steps_rising": rises}
    conv = max(p["position_settling_s"], p["swing_settling_s"])
    res["claims"]["f"] = [
        claim(f"stable convergence within about {CLAIMED_CONVERGENCE_S:g} s (position 2 cm and swing 0.5 deg; "
              f"<= {ABOUT * CLAIMED_CONVERGENCE_S:g} s)", "within 5 s", f"{seconds(conv)} s",
              conv <= ABOUT * CLAIMED_CONVERGENCE_S),
        claim("the energy function decreases (Remark 2)", "monotonically decreasing",
              f"E(0) {energy[0]:.3f} J, max {np.max(energy):.3f} J, end {energy[-1]:.2e} J; rising in {100 * rises:.0f} % of the steps",
              rises == 0.0),
    ]

    # (g) ours: trajectory tracking and the randomised family
    track = get_scenario("track")
    tr_runs = {k: simulate(track, f)[0] for k, f in CONTROLLERS.items()}
    res["runs"]["track"] = tr_runs
    res["track"] = {k: run_metrics(track, r) for k, r in tr_runs.items()}
    rnd = get_scenario("randomized")
    random_metrics = {}
    for k, f in CONTROLLERS.items():
        rm = [run_metrics(rnd, r) for r in simulate(rnd, f, seeds=RANDOM_SEEDS)]
        random_metrics[k] = {key: float(np.mean([v[key] for v in rm])) for key in rm[0]}
        for key in ("position_settling_s", "swing_settling_s"):
            random_metrics[k][f"median_{key}"] = float(np.median([v[key] for v in rm]))
        random_metrics[k]["diverged_count"] = int(sum(v["diverged"] for v in rm))
    res["randomized"] = random_metrics
    return res


# ----------------------------------------------------------------------------------------------------------
# formatting


def tables(res: dict[str, Any]) -> list[Table]:
    m, obs, gm = res["metrics"], res["observers"], res["groups"]
    out = [
        Table("(a)-(b) Figs. 3-5, 9: every controller on `paper` (seed 0)",
              ["controller", "peak swing deg", "swing overshoot deg", "swing settle s", "pos settle 2 cm s",
               "pos settle 5 mm s", "pos RMS t>=10 s m", "RMSE x/y/z m", "resid. energy J", "sat %"],
              [[LABELS[k], f"{v['peak_swing_deg']:.2f}", f"{v['swing_overshoot_deg']:.3f}", seconds(v["swing_settling_s"]),
                seconds(v["position_settling_s"]), seconds(v["position_settling_fine_s"]), f"{v['steady_rms_m']:.4f}",
                f"{v['rmse_x_m']:.3f}/{v['rmse_y_m']:.3f}/{v['rmse_z_m']:.3f}", f"{v['residual_energy_j']:.2e}",
                f"{v['saturation_pct']:.1f}"] for k, v in m.items()],
              notes=["peak swing: largest cable angle from the vertical over the run (the initial swing is "
                     f"{math.degrees(math.acos(math.cos(0.2) * math.cos(0.15))):.2f} deg); swing overshoot: the largest "
                     "swing past zero after the first zero crossing; settling bands 0.5 deg, 2 cm, 5 mm (ours)"]),
        claims_table("(a) anti-swing claims", res["claims"]["a"]),
        claims_table("(b) disturbance-rejection claim", res["claims"]["b"]),
        Table("(c) Figs. 7-8: disturbance estimation, CFO (G1) vs ESO (omega_o = 20 rad/s)",
              ["observer start", "observer", "RMS N", "RMS t>=1 s N", "max |error| N", f"max |d_hat| first {PEAK_WINDOW:g} s N",
               f"converged ({ESTIMATE_BAND:g} N) s"],
              [[start, "CFO" if k == "paper" else "ESO", f"{v['rms_N']:.4f}", f"{v['rms_after_1s_N']:.4f}",
                f"{v['max_error_N']:.3f}", f"{v['initial_peak_N']:.3f}", seconds(v["convergence_s"])]
               for start in ("measured", "zero") for k, v in obs[start].items()],
              notes=["gains: CFO N1 = 2, N2 = 20, eta1 = 0.1, eta2 = 2; ESO Ns = (60, 1200, 8000); RMS per channel "
                     "of the force-level estimate d_hat = (R z3_hat)[:3]"]),
        claims_table("(c) observer claims", res["claims"]["c"]),
        Table("(d) Fig. 9: finite-time tunings vs NF (r = 1, K_p = 2 N/m, K_d = 3 N s/m), CFO G1",
              ["law", "pos settle 2 cm s", "pos settle 5 mm s", "swing settle s", "pos RMS t>=10 s m",
               "nominal: pos RMS t>=10 s m", "randomized median: pos 2 cm / swing s"],
              [[k, seconds(v["position_settling_s"]), seconds(v["position_settling_fine_s"]), seconds(v["swing_settling_s"]),
                f"{v['steady_rms_m']:.5f}", f"{v['nominal_steady_rms_m']:.5f}",
                f"{seconds(v['randomized_median_position_settling_s'])} / {seconds(v['randomized_median_swing_settling_s'])}"]
               for k, v in res["tunings"].items()],
              notes=["'gains at e_ref': K sig^r(e) equals the linear K e at |e| = e_ref (weaker above, stronger below)",
                     "columns 2-5 on `paper`; `nominal` has no disturbance, so its RMS shows chattering at rest"]),
        claims_table("(d) finite-time claims", res["claims"]["d"]),
        Table("(e) Fig. 10: CFO gain groups (N1, N2) = G1 (2, 20), G2 (0.2, 2), G3 (0.2, 0.2), eta = (0.1, 2)",
              ["group", "RMS N", "RMS t>=1 s N", f"converged ({ESTIMATE_BAND:g} N) s", "estimate overshoot %",
               "pos RMS t>=10 s m"],
              [[g, f"{v['rms_N']:.4f}", f"{v['rms_after_1s_N']:.4f}", seconds(v["convergence_s"]), f"{v['overshoot_pct']:.1f}",
                f"{v['closed_loop_rms_m']:.4f}"] for g, v in gm.items()]),
        claims_table("(e) gain-group claims", res["claims"]["e"]),
        claims_table("(f) convergence and energy-function claims", res["claims"]["f"]),
        Table("(g) ours: `track` (1 m circle at 0.5 rad/s, with the disturbance, seed 0)",
              ["controller", "pos RMS t>=10 s m", "peak swing deg", "resid. energy J", "terminated"],
              [[LABELS[k], f"{v['steady_rms_m']:.4f}", f"{v['peak_swing_deg']:.2f}", f"{v['residual_energy_j']:.2e}",
                "yes" if v["diverged"] else "no"] for k, v in res["track"].items()]),
        Table(f"(g) ours: `randomized`, seeds {RANDOM_SEEDS[0]}-{RANDOM_SEEDS[-1]}",
              ["controller", "swing settle s (median)", "pos settle 2 cm s (median)", "pos RMS t>=10 s m (mean)",
               "peak swing deg (mean)", "terminated"],
              [[LABELS[k], seconds(v["median_swing_settling_s"]), seconds(v["median_position_settling_s"]),
                f"{v['steady_rms_m']:.4f}", f"{v['peak_swing_deg']:.2f}", f"{v['diverged_count']}/{len(RANDOM_SEEDS)}"]
               for k, v in res["randomized"].items()],
              notes=["payload mass x U(0.5, 1.5), cable length x U(0.7, 1.3) (controllers told the nominal), "
                     "disturbance x U(0, 2) with random phase, swing U(-0.3, 0.3) rad"]),
    ]
    return out


def _setup_lines(res: dict[str, Any]) -> list[str]:
    s = res["setup"]
    return [
        f"plant (ours, RECOVERED.md 1.9): m_Q = {s['quad_mass_kg']:g} kg, m_L = {s['load_mass_kg']:g} kg, "
        f"l = {s['cable_length_m']:g} m; Ts = {1000 * s['control_period_s']:g} ms, {s['duration_s']:g} s",
        f"`paper` scenario (values ours): set point {s['set_point_m']} m, initial swing {s['initial_swing_rad']} rad, "
        f"d = [0.5 sin 0.5t, 0.5 cos 0.5t, 0.3 sin 0.8t] N",
        "controller (RECOVERED.md 1.8 form, our gains): K_p = 2 N/m, K_d = 3 N s/m matched at 0.05 m, K_s = 2, K_sv = 3; "
        "r = 0.9 (paper); S_Q = 0.011, S_L = 26 (paper) weight the reported energy function",
    ]


def text_report(res: dict[str, Any]) -> str:
    """The plain-text report (what goes to stdout)."""
    return text_section(f"Paper {PAPER}: {TITLE}", _setup_lines(res), tables(res))


DISCUSSION = """
### Where ours differs from the paper, and why we think so

- **Everything numeric in the scenario is ours.** The paper's parameters (from Liang et al., IEEE TIE 2018),
  initial state, set point and disturbance were lost with its equations; `paper` uses RECOVERED.md 1.9's
  proposal. The claims are about orderings, which we check; magnitudes cannot be compared.
- **Peak swing against the PID.** With the load starting at rest at 14.3 deg, the largest cable angle of
  the run is the initial one for every controller that does not pump the swing: PF and PID tie there
  (the claim fails as a tie, not as a reversal). The swing *overshoot* (past zero, Fig. 4's "smaller
  overshoot") and the settling time separate them.
- **Initial peaking of the ESO** appears when the observer starts with an initial-state error (started at
  zero, the classical peaking setting: a peak of about 9 times the disturbance amplitude, table (c)).
  Started at the measured state, as a deployed observer would be, neither observer peaks; the CFO's
  advantage is then its accuracy. Its error transfer from the disturbance, s^3 / p(s), has a triple zero at
  the origin; the ESO's, s (s^2 + Ns1 s + Ns2) / (s + omega_o)^3, only a single one, so a disturbance varying
  at 0.5 rad/s leaves the ESO an error of about 3 x 0.5 / 20 = 7.5 % of its amplitude and the CFO (G1) about
  0.6 % (the analytic ratios at 0.5 rad/s; table (c) measures the RMS errors).
- **Finite-time vs NF** (the issue's question; RECOVERED.md 1.8 found the finite-time law no faster). What
  decides it is where the gains are matched: K sig^r(e) is weaker than the linear K e above e_ref and stronger
  below it. RECOVERED.md 1.8 matched them at 1 m, about the initial error, so the finite-time law only adds
  stiffness in the last centimetres and is no faster (table (d), second row). Matching them at 5 cm (the
  shipped tuning, the paper's r = 0.9) gives a law that is gentler than NF in the large-error phase and
  stiffer near the goal: it reaches 2 cm sooner and settles the swing sooner (on `paper` and on the median of
  the randomized seeds), holds a smaller error against the residual disturbance and ties NF into 5 mm (on
  `paper`), without chattering at rest (`nominal`). The homogeneous exponent pair (velocity power 2r/(1+r))
  damps the swing a little sooner but reaches 2 cm later, and a smaller r (0.7) is slower into 5 mm and on the
  swing. We picked the tuning by hand from a small grid of runs on `paper` (r from 0.7 to 0.9, e_ref from 0.05
  to 0.3 m; those runs are not part of this report); the randomized seeds and `nominal` are the check that it
  is not fitted to one run. NF itself was not retuned: a stiffer linear law would also converge faster near
  the goal but push harder at the start.
- **Trajectory tracking** (`track`, ours): the anti-swing term pulls the quadrotor toward the payload, and
  on an accelerating reference the payload trails by l |a_d| / g, so (44)'s zero-swing target costs a
  tracking bias of about K_s l |a_d| / (g K_p) (table (g): WA tracks the circle an order of magnitude closer than PF).
  A swing target from the reference acceleration would remove it; it needs the reference's jerk for its
  rate term, which our references do not carry. We left the paper's (44).
- **Gain groups.** Larger CFO gains track better and faster, as the paper says; the "higher overshoot"
  that the paper attributes to larger gains does not appear in our estimate (the small-gain groups lag and
  overshoot more), which may come from a different observer start or eta of the paper's runs (eta1, eta2
  are not recoverable; ours are a re-implementation's 0.1 and 2).
- **Remark 2's energy function.** E = S_Q f_Q + S_L E_L with the velocity errors of (42)-(45) rises while
  the quadrotor accelerates toward the set point (the load's velocity error grows), so it is not monotone
  in our runs; it decays to ~0 at the end. The paper's E includes terms of (49) that were lost, so this is a
  check of our reconstruction, not of the paper's proof.
- **The ADO comparison** of Figs. 7-8 is not reproduced (no rival of ours; the issue did not ask for it).
"""


def markdown_report(res: dict[str, Any]) -> str:
    """The Markdown section that docs/REPRODUCTION.md includes."""
    return markdown_section(f"Paper {PAPER}: {TITLE}", regenerate_intro(PAPER), _setup_lines(res), tables(res),
                            DISCUSSION)


def json_report(res: dict[str, Any]) -> dict[str, Any]:
    return results_json(PAPER, TITLE, res,
                        conventions="SI units as in key names (deg where named); never settled = \"inf\"")


def plot(res: dict[str, Any], plot_dir: str | os.PathLike[str]) -> list[str]:
    """``004_swing.png`` (alpha, beta of PF, WA, PID), ``004_position.png`` (position errors of PF, NF, PID,
    WDO), ``004_estimate.png`` (d and the CFO/ESO estimates, both starts), ``004_groups.png`` (G1-G3
    estimation errors). Angles in deg, time in s."""
    figures = FigureWriter(plot_dir, dpi=100)
    plt, save = figures.plt, figures.save
    runs = res["runs"]["paper"]

    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for k in ("paper", "wa", "pid"):
        r = runs[k]
        for i, name in enumerate(("alpha", "beta")):
            ax[i].plot(r["time"], np.rad2deg(r["swing"][:, i]), label=LABELS[k], lw=1)
            ax[i].set_ylabel(f"{name} (deg)")
    ax[0].legend()
    ax[0].set_title("Figs. 3-4: swing angles, scenario `paper`")
    ax[-1].set_xlabel("time (s)")
    save(fig, "004_swing.png")

    fig, ax = plt.subplots(figsize=(8, 4))
    for k in ("paper", "nf", "pid", "wdo"):
        r = runs[k]
        ax.plot(r["time"], np.linalg.norm(r["tracking_error"], axis=1), label=LABELS[k], lw=1)
    ax.set_yscale("log")
    ax.set(xlabel="time (s)", ylabel="||p_Q - p_Qd|| (m)", title="Figs. 5, 9: position error")
    ax.legend()
    ax.grid(alpha=0.3)
    save(fig, "004_position.png")

    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    r = runs["paper"]
    for i in range(3):
        ax[i].plot(r["time"], r["disturbance"][:, i], "k", lw=1.5, label="d")
        for label, rr in (("CFO", runs["paper"]), ("ESO", runs["eso"]), ("CFO, zero start", res["runs"]["zero_start"]["paper"]),
                          ("ESO, zero start", res["runs"]["zero_start"]["eso"])):
            ax[i].plot(rr["estimate_time"], rr["estimate"][:, i], lw=0.9, label=label)
        ax[i].set_ylim(-1.5, 1.5)
        ax[i].set_ylabel(f"d_{'xyz'[i]} (N)")
    ax[0].legend(fontsize=8, ncol=3)
    ax[0].set_title("Figs. 7-8: disturbance and estimates (clipped at +-1.5 N)")
    ax[-1].set_xlabel("time (s)")
    save(fig, "004_estimate.png")

    fig, ax = plt.subplots(figsize=(8, 4))
    for g, rr in res["runs"]["groups"].items():
        ax.plot(rr["estimate_time"], np.linalg.norm(rr["estimate"] - rr["disturbance"][:-1], axis=1), label=g, lw=1)
    ax.set_yscale("log")
    ax.set(xlabel="time (s)", ylabel="||d_hat - d|| (N)", title="Fig. 10: CFO gain groups")
    ax.legend()
    save(fig, "004_groups.png")
    return figures.written


def run(json_path: str | os.PathLike[str] | None = None, plot_dir: str | os.PathLike[str] | None = None,
        markdown_path: str | os.PathLike[str] | None = None) -> int:
    """Run paper 004's reproduction, print the tables, write the requested files; return 0."""
    def terminated(res: dict[str, Any]) -> list[str]:
        out = [f"{name}/{k}: {r['termination']}" for name in ("paper", "track")
               for k, r in res["runs"][name].items() if r["termination"]]
        out += [f"randomized/{k}: {v['diverged_count']} of {len(RANDOM_SEEDS)}" for k, v in res["randomized"].items()
                if v["diverged_count"]]
        return out

    return run_paper(compute, text_report, json_report, markdown_report, plot, json_path=json_path,
                     plot_dir=plot_dir, markdown_path=markdown_path, terminated=terminated)
