"""Reproduction of paper 000: quadrotor attitude tracking with virtual-control-law saturation.

Paper: "Attitude tracking control for quadrotor drones with virtual control law saturation and finite-time
convergence" (seed text ``000_c9801aa6488b3d61.txt``; RECOVERED.md section 5). It compares its finite-time
command-filtered backstepping with virtual-control-law saturation (our ``"paper"`` expert,
:class:`baselines.quadrotor_attitude.FiniteTimeBackstepping`) with "a method from literature that does not
consider virtual control law saturation" (our ``"literature"`` controller,
:class:`baselines.quadrotor_attitude.LiteratureBackstepping`). We add our cascaded PID (``"pid"``) as the
baseline every quadrotor user knows; the paper has no PID.

Three experiments, all on ``uavgym/QuadrotorAttitude-v0`` with seed :data:`SEED` (the scenarios are
deterministic, the seed only fixes the env's generator):

1. **Simulation table** (paper, Sec. "Simulation", comparison table): scenario ``"paper"``, the three
   controllers; settling time, roll overshoot, saturation occurrence, steady-state RMS tracking error, and
   the disturbance-observer estimation error.
2. **m1 sweep** (paper, Sec. "Parameter Study and Discussion"): the expert with m1 = 1.5 / 15 / 30, every
   other gain the paper's, on ``"paper"``.
3. **Platform-test analogue** (paper, Sec. "Quadrotor Drone Experimental Platform"): scenario
   ``"paper-step"`` (our reading of the paper's "step-like change in the roll angle": 0.2 rad at t = 1 s),
   the three controllers, with the paper's qualitative observations checked as pass/fail.

Metric definitions (ours, from :mod:`uavgym.metrics`; the paper defines none beyond the settling band):

- *settling time* (s): :func:`uavgym.metrics.settling_time` with band :data:`uavgym.metrics.SETTLING_BAND`
  = 0.02 rad (the paper's "|error| < 0.02 rad"), on the largest of the three axis errors ("3 axes") and on
  the roll error alone; counted from t0 = 0 (``paper``) or from the step time t0 = 1 s (``paper-step``).
  ``inf`` = still outside the band at the end of the run.
- *overshoot* (%): :func:`uavgym.metrics.overshoot` of the roll error with scale = the roll reference's
  size (amplitude 0.2 rad of the sinusoid, or the 0.2 rad step height), times 100.
- *saturation occurrence*: over the whole run, the fraction (%) of control periods in which any commanded
  torque is at or beyond tau_bar, the number of separate saturated intervals
  (:func:`uavgym.metrics.saturation_occurrence`), the first and last saturated instant, and whether every
  saturated period lies in [t0, t0 + :data:`INITIAL_TRANSIENT`) ("initial transient only"; true when the
  input never saturates).
- *steady-state RMS* (rad): :func:`uavgym.metrics.steady_state_rms` over t >= the scenario's
  ``steady_state_from`` (5 s): of the roll error (the paper's table reports one number for a roll-only
  reference) and of the 3-axis error vector norm. The *steady-state max* is max |roll error| over the same
  window.
- *disturbance-estimation error* (N m): :func:`uavgym.metrics.estimation_error_rms` of d_hat - d per axis
  over t >= :data:`ESTIMATION_FROM`, and the same relative to the disturbance's own RMS there (%), for the
  two observer-based controllers.
- *peak torque ratio*: max |commanded torque| / tau_bar over the run (> 1: the command was clipped).
- *input total variation* (N m): sum over periods and axes of |tau_k+1 - tau_k| of the applied torque,
  from t0 on: our measure of how smooth the input is.

Claims of the form "A is lower / faster / less often than B" pass only if the difference exceeds
:data:`TIE_REL` (1 %) of the larger number; closer is reported as a tie and fails. The paper's vague words
("no noticeable", "clear") get our thresholds :data:`NO_OVERSHOOT_PCT` and :data:`CLEAR_OVERSHOOT_PCT`.

JSON conventions (``--json``): SI units as in the key names (``_s``, ``_rad``, ``_Nm``, ``_pct``); plain
floats; an infinite settling time is written as the string ``"inf"`` (``float("inf")`` parses it); absent
quantities (no observer, never saturated) are ``null``; claim verdicts are ``true`` / ``false``, or ``null``
where the paper's wording gives nothing to check against.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Sequence

import gymnasium as gym
import numpy as np

import uavgym  # noqa: F401  (registers the env ids)
from baselines import make_controller
from baselines.quadrotor_attitude import BacksteppingGains, FiniteTimeBackstepping, PrintedLawBackstepping
from baselines.reproduction.report import (
    FigureWriter, Table, claim, claims_table, jsonable, lower, markdown_section, regenerate_intro, run_paper,
    seconds, text_section, tie,
)
from uavgym import metrics
from uavgym.rollout import rollout
from uavgym.scenarios.quadrotor_attitude import AttitudeScenario, get_scenario

PAPER = "000"
TITLE = "Quadrotor attitude tracking with virtual-control-law saturation and finite-time convergence"
ENV_ID = "uavgym/QuadrotorAttitude-v0"
SEED = 0
"""Seed of every run (the scenarios used here draw nothing random)."""

CONTROLLERS = ("paper", "literature", "pid")
"""Controller names (:data:`baselines.EXPERTS`): the paper's expert, its comparison method, our PID."""
LABELS = {"paper": "proposed", "literature": "literature", "pid": "PID (ours)"}
OBSERVER_BASED = ("paper", "literature")

MAIN_SCENARIO = "paper"
STEP_SCENARIO = "paper-step"

INITIAL_TRANSIENT = 2.0
"""Length (s) of the window after t0 that we call the "initial transient" (our choice)."""
ESTIMATION_FROM = 5.0
"""Start (s) of the window of the disturbance-estimation error (our choice: after the transient)."""
NO_OVERSHOOT_PCT = 5.0
"""Our threshold for the paper's "no noticeable overshoot" (%)."""
CLEAR_OVERSHOOT_PCT = 10.0
"""Our threshold for the paper's "clear overshoot" (%)."""

TIE_REL = 0.01
"""Two numbers closer than this fraction of the larger are a tie: a claim "A is lower than B" then fails
(our choice; e.g. the two backstepping variants' steady-state RMS agree to 1e-7 rad)."""

M1_VALUES = (1.5, 15.0, 30.0)
"""The paper's m1 sweep values (Sec. "Parameter Study and Discussion")."""

PAPER_SIMULATION = {
    "settling_time_s": {"paper": 0.8, "literature": 1.2},
    "overshoot_roll_pct": {"paper": 4.0, "literature": 18.0},
    "saturation": {"paper": "only at initial transient", "literature": "multiple times during transient"},
    "steady_state_rms_roll_rad": {"paper": 0.0052, "literature": 0.0068},
    "disturbance_estimation": "the observation error converges to near zero rapidly",
}
"""Paper 000, Sec. "Simulation", comparison table ("~0.8 s" is stored as 0.8, and so on) and its text."""

PAPER_M1 = {
    1.5: {"settling_time_s": 1.5, "overshoot_pct": 2.0, "steady_state_error_below_rad": 0.01,
          "remark": "Slower response, low gain."},
    15.0: {"settling_time_s": 0.7, "overshoot_pct": 5.0, "steady_state_error_below_rad": 0.005,
           "remark": "Good balance of speed and overshoot."},
    30.0: {"settling_time_s": 0.5, "overshoot_pct": 8.0, "steady_state_error_below_rad": 0.005,
           "remark": "Faster response but increased overshoot."},
}
"""Paper 000, Sec. "Parameter Study and Discussion", m1 table ("~1.5 s" stored as 1.5, "< 0.01 rad" as 0.01)."""

PAPER_PLATFORM = {
    "tracking": "The proposed method achieved tracking without noticeable overshoot, while the baseline "
                "method exhibited clear overshoot.",
    "error_convergence": "Errors under the proposed controller converged more smoothly and remained within a "
                         "smaller bound.",
    "input_activity": "Input signals were smoother and less frequently at the saturation limit compared to "
                      "the baseline.",
}
"""Paper 000, Sec. "Quadrotor Drone Experimental Platform", observation table (qualitative only)."""


# ----------------------------------------------------------------------------------------------------------
# running and measuring


def _simulate(scenario: str, controller: str, gains: BacksteppingGains | None = None) -> dict[str, Any]:
    """One recorded episode (:func:`uavgym.rollout.rollout`) of a named controller, or of the expert with
    ``gains``, on ``scenario``; ``controller="printed"`` is :class:`PrintedLawBackstepping`."""
    env = gym.make(ENV_ID, scenario=scenario)
    try:
        spec = env.unwrapped.control_spec
        if controller == "printed":
            ctrl = PrintedLawBackstepping(spec, 1)
        elif gains is not None:
            ctrl = FiniteTimeBackstepping(spec, 1, gains)
        else:
            ctrl = make_controller(ENV_ID, controller, spec)
        return rollout(env, ctrl, seed=SEED)
    finally:
        env.close()


def measure(run: dict[str, Any], scenario: AttitudeScenario, torque_limit: float, t0: float = 0.0) -> dict[str, Any]:
    """All the numbers of one run (definitions in the module docstring).

    :param run: a :func:`uavgym.rollout.rollout` record
    :param scenario: the scenario it ran (reference size and steady-state window come from it)
    :param torque_limit: tau_bar (N m)
    :param t0: start of the response (s): 0 for ``paper``, the step time for ``paper-step``
    """
    t = np.asarray(run["time"], dtype=float)
    e = np.asarray(run["tracking_error"], dtype=float)
    roll = e[:, 0]
    scale = float(scenario.reference.scale()[0])
    band = metrics.SETTLING_BAND
    t_in = t[:-1]  # start of each control period, one per input row
    sat = np.asarray(run["saturated"], dtype=bool)
    occurrence = metrics.saturation_occurrence(sat)
    sat_times = t_in[np.any(sat, axis=1)]
    transient_only = bool(np.all((sat_times >= t0) & (sat_times < t0 + INITIAL_TRANSIENT)))
    ss_from = scenario.steady_state_from
    steady = t >= ss_from
    applied = np.asarray(run["applied_input"], dtype=float)[t_in >= t0]
    out: dict[str, Any] = {
        "termination": run["termination"],
        "steps": int(run["steps"]),
        "settling_time_s": metrics.settling_time(t, e, band=band, t0=t0),
        "settling_time_roll_s": metrics.settling_time(t, roll, band=band, t0=t0),
        "overshoot_roll_pct": 100.0 * metrics.overshoot(t, roll, scale, band=band, t0=t0),
        "saturation_pct": 100.0 * occurrence.fraction,
        "saturation_intervals": int(occurrence.intervals),
        "saturation_first_s": float(sat_times[0]) if sat_times.size else None,
        "saturation_last_s": float(sat_times[-1]) if sat_times.size else None,
        "saturation_initial_transient_only": transient_only,
        "peak_torque_ratio": float(np.max(np.abs(run["commanded_input"])) / torque_limit),
        "input_total_variation_Nm": float(np.sum(np.abs(np.diff(applied, axis=0)))),
        "max_error_after_t0_rad": float(np.max(np.abs(e[t >= t0]))),
        "steady_state_rms_roll_rad": metrics.steady_state_rms(t, roll, ss_from),
        "steady_state_rms_rad": metrics.steady_state_rms(t, e, ss_from),
        "steady_state_max_roll_rad": float(np.max(np.abs(roll[steady]))),
        "disturbance_estimation_rms_Nm": None,
        "disturbance_estimation_rms_rel_pct": None,
    }
    if "estimate" in run:
        est_t = np.asarray(run["estimate_time"], dtype=float)
        truth = np.asarray(run["disturbance"], dtype=float)[:-1]  # d at the instants the estimate was made
        err = metrics.estimation_error_rms(est_t, run["estimate"], truth, t_from=ESTIMATION_FROM)
        size = metrics.rmse_per_axis(truth[est_t >= ESTIMATION_FROM])
        out["disturbance_estimation_rms_Nm"] = [float(v) for v in err]
        out["disturbance_estimation_rms_rel_pct"] = [float(100.0 * a / b) if b > 0 else None for a, b in zip(err, size)]
        out["disturbance_rms_Nm"] = [float(v) for v in size]
    return out


@dataclass
class Results:
    """Everything one reproduction produced: the measured numbers, the claims, and the raw runs for plots."""

    setup: dict[str, Any]
    main: dict[str, dict[str, Any]]
    sweep: dict[float, dict[str, Any]]
    step: dict[str, dict[str, Any]]
    claims: dict[str, list[dict[str, Any]]]
    printed: dict[str, Any] = field(default_factory=dict)
    runs: dict[str, dict[str, Any]] = field(default_factory=dict)
    sweep_runs: dict[float, dict[str, Any]] = field(default_factory=dict)
    step_runs: dict[str, dict[str, Any]] = field(default_factory=dict)


def _increasing(values: Sequence[float]) -> bool:
    """Each value higher than the one before, by more than a tie (:data:`TIE_REL`)."""
    return all(lower(a, b, TIE_REL) for a, b in zip(values, values[1:]))


def _pair(a: str, b: str, x: float, y: float, unit: str) -> str:
    """``"a vs b unit"``, flagged when the two numbers tie."""
    return f"{a} vs {b} {unit}".rstrip() + (f" (tie within {100 * TIE_REL:g} %)" if tie(x, y, TIE_REL) else "")


def compute() -> Results:
    """Run the three experiments and check the paper's claims against our numbers."""
    main_sc, step_sc = get_scenario(MAIN_SCENARIO), get_scenario(STEP_SCENARIO)
    probe = gym.make(ENV_ID, scenario=MAIN_SCENARIO)
    params = probe.unwrapped.params
    probe.close()
    tau_bar = float(params.torque_limit)
    defaults = BacksteppingGains()
    t_step = float(getattr(step_sc.reference, "t_start", 0.0))
    t_grid = np.arange(main_sc.num_steps + 1) * main_sc.control_period

    def peak_rate(sc: AttitudeScenario) -> float:
        """max over the run of abs(dTheta_d/dt) (rad/s): W = I at zero attitude, so this is Theorem 1's
        lower bound on alpha_bar_d for a roll-only reference."""
        return float(np.max(np.abs(sc.reference(t_grid)[:, 1, :])))

    runs = {name: _simulate(MAIN_SCENARIO, name) for name in CONTROLLERS}
    main = {name: measure(run, main_sc, tau_bar) for name, run in runs.items()}
    sweep_runs = {m1: _simulate(MAIN_SCENARIO, "paper", replace(defaults, m1=m1)) for m1 in M1_VALUES}
    sweep = {m1: measure(run, main_sc, tau_bar) for m1, run in sweep_runs.items()}
    step_runs = {name: _simulate(STEP_SCENARIO, name) for name in CONTROLLERS}
    step = {name: measure(run, step_sc, tau_bar, t0=t_step) for name, run in step_runs.items()}

    setup = {
        "env_id": ENV_ID,
        "seed": SEED,
        "scenarios": {MAIN_SCENARIO: main_sc.description, STEP_SCENARIO: step_sc.description},
        "duration_s": main_sc.duration,
        "control_period_s": main_sc.control_period,
        "torque_limit_Nm": tau_bar,
        "virtual_limit_rad_s": defaults.virtual_limit,
        "initial_attitude_rad": list(main_sc.initial_attitude),
        "initial_rate_rad_s": list(main_sc.initial_rate),
        "m1_default": defaults.m1,
        "settling_band_rad": metrics.SETTLING_BAND,
        "overshoot_scale_rad": float(main_sc.reference.scale()[0]),
        "steady_state_from_s": main_sc.steady_state_from,
        "estimation_from_s": ESTIMATION_FROM,
        "initial_transient_s": INITIAL_TRANSIENT,
        "step_time_s": t_step,
        "no_overshoot_threshold_pct": NO_OVERSHOOT_PCT,
        "clear_overshoot_threshold_pct": CLEAR_OVERSHOOT_PCT,
        "tie_relative": TIE_REL,
        "peak_reference_rate_rad_s": {MAIN_SCENARIO: peak_rate(main_sc), STEP_SCENARIO: peak_rate(step_sc)},
    }

    p, lit = main["paper"], main["literature"]
    main_claims = [
        claim("proposed settles faster than literature (3 axes)", "~0.8 s vs ~1.2 s",
               _pair(seconds(p["settling_time_s"]), seconds(lit["settling_time_s"]), p["settling_time_s"],
                     lit["settling_time_s"], "s"),
               lower(p["settling_time_s"], lit["settling_time_s"], TIE_REL)),
        claim("proposed overshoots less than literature (roll)", "~4 % vs ~18 %",
               _pair(f"{p['overshoot_roll_pct']:.1f}", f"{lit['overshoot_roll_pct']:.1f}", p["overshoot_roll_pct"],
                     lit["overshoot_roll_pct"], "%"),
               lower(p["overshoot_roll_pct"], lit["overshoot_roll_pct"], TIE_REL)),
        claim(f"proposed: saturation only in the initial transient (first {INITIAL_TRANSIENT:g} s)",
               "only at initial transient", _saturation_summary(p), p["saturation_initial_transient_only"]),
        claim("literature: saturates multiple times (>= 2 intervals)", "multiple times during transient",
               _saturation_summary(lit), lit["saturation_intervals"] >= 2),
        claim("proposed has the lower steady-state RMS (roll)", "0.0052 vs 0.0068 rad",
               _pair(_rad(p["steady_state_rms_roll_rad"]), _rad(lit["steady_state_rms_roll_rad"]),
                     p["steady_state_rms_roll_rad"], lit["steady_state_rms_roll_rad"], "rad"),
               lower(p["steady_state_rms_roll_rad"], lit["steady_state_rms_roll_rad"], TIE_REL)),
        claim("disturbance-estimation error converges to near zero", "near zero, rapidly",
               "rel. RMS after {:g} s: {}".format(
                   ESTIMATION_FROM, ", ".join(f"{v:.1f} %" for v in p["disturbance_estimation_rms_rel_pct"])),
               None),
    ]

    settle = [sweep[m1]["settling_time_s"] for m1 in M1_VALUES]
    over = [sweep[m1]["overshoot_roll_pct"] for m1 in M1_VALUES]
    sweep_claims = [
        claim(f"m1 = {m1:g}: steady-state error < {PAPER_M1[m1]['steady_state_error_below_rad']:g} rad "
               "(max abs roll error after 5 s)",
               f"< {PAPER_M1[m1]['steady_state_error_below_rad']:g} rad",
               f"{_rad(sweep[m1]['steady_state_max_roll_rad'])} rad",
               sweep[m1]["steady_state_max_roll_rad"] < PAPER_M1[m1]["steady_state_error_below_rad"])
        for m1 in M1_VALUES
    ] + [
        claim("larger m1 -> faster settling (3 axes)", "~1.5 > ~0.7 > ~0.5 s",
               ", ".join(seconds(v) for v in settle) + " s", _increasing(settle[::-1])),
        claim("larger m1 -> more overshoot (roll)", "~2 < ~5 < ~8 %",
               ", ".join(f"{v:.1f}" for v in over) + " %", _increasing(over)),
    ]

    sp, sl = step["paper"], step["literature"]
    step_claims = [
        claim(f"proposed: no noticeable overshoot (< {NO_OVERSHOOT_PCT:g} %, our threshold)", "none noticeable",
               f"{sp['overshoot_roll_pct']:.1f} %", sp["overshoot_roll_pct"] < NO_OVERSHOOT_PCT),
        claim(f"baseline (literature): clear overshoot (> {CLEAR_OVERSHOOT_PCT:g} %, our threshold)", "clear",
               f"{sl['overshoot_roll_pct']:.1f} %", sl["overshoot_roll_pct"] > CLEAR_OVERSHOOT_PCT),
        claim("proposed: errors within a smaller bound (max error after the step)", "smaller bound",
               _pair(_rad(sp["max_error_after_t0_rad"]), _rad(sl["max_error_after_t0_rad"]),
                     sp["max_error_after_t0_rad"], sl["max_error_after_t0_rad"], "rad"),
               lower(sp["max_error_after_t0_rad"], sl["max_error_after_t0_rad"], TIE_REL)),
        claim("proposed: input less often at the saturation limit", "less often",
               _pair(f"{sp['saturation_pct']:.2f}", f"{sl['saturation_pct']:.2f}", sp["saturation_pct"],
                     sl["saturation_pct"], "% of time"),
               lower(sp["saturation_pct"], sl["saturation_pct"], TIE_REL)),
        claim("proposed: smoother input (total variation after the step, our measure)", "smoother",
               _pair(f"{sp['input_total_variation_Nm']:.2f}", f"{sl['input_total_variation_Nm']:.2f}",
                     sp["input_total_variation_Nm"], sl["input_total_variation_Nm"], "N m"),
               lower(sp["input_total_variation_Nm"], sl["input_total_variation_Nm"], TIE_REL)),
    ]
    printed = measure(_simulate(MAIN_SCENARIO, "printed"), main_sc, tau_bar)
    return Results(setup, main, sweep, step, {"simulation": main_claims, "m1_sweep": sweep_claims,
                                                  "platform_step": step_claims},
                   printed=printed, runs=runs, sweep_runs=sweep_runs, step_runs=step_runs)


# ----------------------------------------------------------------------------------------------------------
# formatting


def _rad(x: float) -> str:
    return f"{x:.4f}"


def _diff(ours: float, paper: float, digits: int) -> str:
    """``ours - paper`` and the relative difference in % of the paper's value."""
    if math.isinf(ours):
        return "inf"
    return f"{ours - paper:+.{digits}f} ({100.0 * (ours - paper) / paper:+.0f} %)"


def _saturation_summary(m: dict[str, Any]) -> str:
    n = m["saturation_intervals"]
    if n == 0:
        return "never saturated"
    word = "interval" if n == 1 else "intervals"
    return f"{n} {word} in {m['saturation_first_s']:.2f}-{m['saturation_last_s']:.2f} s"


def _rate_note(setup: dict[str, Any], scenario: str) -> str:
    """Whether the reference's peak rate exceeds the virtual-law limit (Theorem 1 asks alpha_bar_d >= it)."""
    peak, limit = setup["peak_reference_rate_rad_s"][scenario], setup["virtual_limit_rad_s"]
    if limit is None:
        return f"Peak reference rate {peak:.2f} rad/s; no virtual-law limit."
    if peak > limit:
        return (f"Peak reference rate {peak:.2f} rad/s > alpha_bar_d = {limit:g} rad/s: the rate part of "
                "Theorem 1's condition does not hold here, and the saturated virtual law caps the proposed "
                "controller's rate.")
    return (f"Peak reference rate {peak:.2f} rad/s <= alpha_bar_d = {limit:g} rad/s (the rate part of "
            "Theorem 1's condition holds).")


def tables(res: Results) -> list[Table]:
    """The reproduction's tables, in print order."""
    m = res.main
    ps = PAPER_SIMULATION
    none = "-"

    def rows_for(label: str, key: str, fmt: Callable[[Any], str], paper: dict[str, Any] | None,
                 digits: int | None, approx: bool = True) -> list[list[str]]:
        """One row per controller; ``paper`` holds the paper's value per controller ("~" if ``approx``)."""
        rows = []
        for i, name in enumerate(CONTROLLERS):
            ours = m[name][key]
            pv = paper.get(name) if paper else None
            pcell = none if pv is None else (pv if isinstance(pv, str) else f"{'~' if approx else ''}{pv:g}")
            dcell = _diff(ours, pv, digits) if (digits is not None and isinstance(pv, (int, float))) else ""
            rows.append([label if i == 0 else "", LABELS[name], pcell, fmt(ours), dcell])
        return rows

    sim_rows: list[list[str]] = []
    sim_rows += rows_for("Settling time, 3 axes (s)", "settling_time_s", seconds, ps["settling_time_s"], 2)
    sim_rows += rows_for("Settling time, roll only (s)", "settling_time_roll_s", seconds, ps["settling_time_s"], 2)
    sim_rows += rows_for("Max. roll overshoot (%)", "overshoot_roll_pct", lambda v: f"{v:.1f}",
                         ps["overshoot_roll_pct"], 1)
    sim_rows += rows_for("Saturation occurrence", "saturation_intervals",
                         lambda v: "", ps["saturation"], None)
    for row, name in zip(sim_rows[-3:], CONTROLLERS):
        row[3] = _saturation_summary(m[name])
    sim_rows += rows_for("Saturated time (%)", "saturation_pct", lambda v: f"{v:.2f}", None, None)
    sim_rows += rows_for(f"Saturation only in first {INITIAL_TRANSIENT:g} s", "saturation_initial_transient_only",
                         lambda v: "yes" if v else "no", None, None)
    sim_rows += rows_for("Peak commanded torque / tau_bar", "peak_torque_ratio", lambda v: f"{v:.2f}", None, None)
    sim_rows += rows_for("Steady-state RMS, roll (rad)", "steady_state_rms_roll_rad", _rad,
                         ps["steady_state_rms_roll_rad"], 4, approx=False)
    sim_rows += rows_for("Steady-state RMS, 3 axes (rad)", "steady_state_rms_rad", _rad, None, None)
    setup = res.setup
    sim = Table(
        f"Paper 000, simulation table: scenario '{MAIN_SCENARIO}', seed {SEED}",
        ["Metric", "Method", "Paper", "Ours", "Ours - paper (rel.)"],
        sim_rows,
        notes=[
            f"Settling: abs(error) < {setup['settling_band_rad']:g} rad to the end; overshoot: roll error past zero "
            f"/ {setup['overshoot_scale_rad']:g} rad; steady state: t >= {setup['steady_state_from_s']:g} s; "
            "saturation: any commanded axis at tau_bar.",
            "The paper has no PID; that row is ours.",
            _rate_note(setup, MAIN_SCENARIO),
        ],
    )

    do_rows = []
    for axis, label in enumerate(("roll (x)", "pitch (y)", "yaw (z)")):
        row = [label, f"{m['paper']['disturbance_rms_Nm'][axis]:.3f}"]
        for name in OBSERVER_BASED:
            err = m[name]["disturbance_estimation_rms_Nm"][axis]
            rel = m[name]["disturbance_estimation_rms_rel_pct"][axis]
            row.append(f"{err:.4f} ({rel:.1f} %)")
        do_rows.append(row)
    do = Table(
        f"Paper 000, disturbance observer: RMS of d_hat - d for t >= {ESTIMATION_FROM:g} s",
        ["Axis", "RMS of d (N m)", "proposed (N m, rel.)", "literature (N m, rel.)"],
        do_rows,
        notes=[f"Paper: \"{ps['disturbance_estimation']}\" (no number given)."],
    )

    sweep_rows = []
    paper_default = {"settling_time_s": ps["settling_time_s"]["paper"],
                     "overshoot_pct": ps["overshoot_roll_pct"]["paper"]}
    entries = sorted([(m1, PAPER_M1[m1], res.sweep[m1]) for m1 in M1_VALUES]
                     + [(setup["m1_default"], paper_default, m["paper"])], key=lambda x: x[0])
    for m1, pv, ours in entries:
        bound = pv.get("steady_state_error_below_rad")
        sweep_rows.append([
            f"{m1:g}" + (" (paper's gain)" if m1 == setup["m1_default"] else ""),
            f"~{pv['settling_time_s']:g}", seconds(ours["settling_time_s"]),
            _diff(ours["settling_time_s"], pv["settling_time_s"], 2),
            f"~{pv['overshoot_pct']:g}", f"{ours['overshoot_roll_pct']:.1f}",
            _diff(ours["overshoot_roll_pct"], pv["overshoot_pct"], 1),
            f"< {bound:g}" if bound is not None else "0.0052 (RMS)",
            _rad(ours["steady_state_rms_roll_rad"]), _rad(ours["steady_state_max_roll_rad"]),
        ])
    sweep = Table(
        f"Paper 000, m1 sweep: proposed controller on '{MAIN_SCENARIO}', other gains the paper's",
        ["m1", "Settling paper (s)", "ours", "ours - paper", "Overshoot paper (%)", "ours", "ours - paper",
         "SS error paper (rad)", "ours RMS", "ours max"],
        sweep_rows,
        notes=["Settling: 3 axes; overshoot: roll; steady-state (SS) error: roll, t >= "
               f"{setup['steady_state_from_s']:g} s (RMS and max abs). The m1 = {setup['m1_default']:g} row is the "
               "paper's simulation-table gain, for reference."],
    )

    step_rows = []
    for name in CONTROLLERS:
        s = res.step[name]
        step_rows.append([LABELS[name], seconds(s["settling_time_s"]), seconds(s["settling_time_roll_s"]),
                          f"{s['overshoot_roll_pct']:.1f}", _rad(s["max_error_after_t0_rad"]),
                          f"{s['saturation_pct']:.2f}", str(s["saturation_intervals"]),
                          f"{s['peak_torque_ratio']:.2f}", f"{s['input_total_variation_Nm']:.2f}",
                          _rad(s["steady_state_rms_roll_rad"])])
    step = Table(
        f"Paper 000, platform-test analogue: scenario '{STEP_SCENARIO}' (roll step of "
        f"{get_scenario(STEP_SCENARIO).reference.scale()[0]:g} rad at t0 = {setup['step_time_s']:g} s)",
        ["Method", "Settling 3 axes (s)", "Settling roll (s)", "Overshoot (%)", "Max error (rad)",
         "Saturated (%)", "Sat. intervals", "Peak torque / tau_bar", "Input TV (N m)", "SS RMS roll (rad)"],
        step_rows,
        notes=["Settling and overshoot counted from t0; max error and input total variation (TV) over t >= t0. "
               "The paper reports this experiment only qualitatively (claims below).",
               _rate_note(setup, STEP_SCENARIO)],
    )
    reading = Table(
        f"Paper 000, reading of the control laws: scenario '{MAIN_SCENARIO}'",
        ["Control laws", "Settling 3 axes (s)", "Overshoot (%)", "SS RMS roll (rad)", "Paper SS RMS (rad)"],
        [[label, seconds(r["settling_time_s"]), f"{r['overshoot_roll_pct']:.1f}", _rad(r["steady_state_rms_roll_rad"]),
          _rad(ps["steady_state_rms_roll_rad"]["paper"])]
         for label, r in (("ours (d_i linear gains, as the paper's Lyapunov bound needs)", m["paper"]),
                          ("as printed (m1 on z1, unit gain on gamma1; m2 and unit gain on gamma2)", res.printed))],
        notes=["Both rows: the paper's gains, the same observer, filter, compensation signals and limits; "
               "only alpha_d and tau differ (baselines.quadrotor_attitude.PrintedLawBackstepping)."],
    )
    return [
        sim, do, reading, claims_table("Paper 000, simulation claims", res.claims["simulation"]),
        sweep, claims_table("Paper 000, m1 sweep claims", res.claims["m1_sweep"]),
        step, claims_table("Paper 000, platform-test claims (on our step scenario)", res.claims["platform_step"]),
    ]


def _setup_lines(res: Results) -> list[str]:
    s = res.setup
    return [
        f"env {s['env_id']}, seed {s['seed']}, {s['duration_s']:g} s at a {1000 * s['control_period_s']:g} ms "
        "control period",
        f"our choices (the paper gives none): tau_bar = {s['torque_limit_Nm']:g} N m per axis, "
        f"virtual-law limit alpha_bar_d = {s['virtual_limit_rad_s']:g} rad/s, "
        f"initial attitude {s['initial_attitude_rad']} rad at rest; "
        f"step scenario: our reading of the platform test",
        "proposed = finite-time command-filtered backstepping with virtual-law saturation; literature = the same "
        "without it (our reading, RECOVERED.md 5.3); PID = our cascaded PID",
    ]


def text_report(res: Results) -> str:
    """The whole plain-text report (what goes to stdout)."""
    return text_section(f"Paper 000: {TITLE}", _setup_lines(res), tables(res))


def markdown_report(res: Results) -> str:
    """The Markdown section that docs/REPRODUCTION.md includes."""
    bullets = _setup_lines(res) + [
        "Metric definitions are ours (module docstring of `baselines/reproduction/paper000.py`); the paper "
        "gives only the settling band.",
    ]
    return markdown_section(f"Paper 000: {TITLE}", regenerate_intro(PAPER), bullets, tables(res), DISCUSSION)


DISCUSSION = """
### Where ours differs from the paper, and why we think so

- **The paper is a rewrite without an initial state, tau_bar, virtual-law limit or comparison method.**
  All four are our choices (above), so absolute settling times and overshoots are not expected to match;
  the comparisons between methods are what we check.
- **Settling is faster than the paper's ~0.8 s / ~1.2 s.** We read the gains so that d1, d2 are the linear
  gains of the compensated errors, which is what the paper's own Lyapunov bound
  (V2_dot <= -sum d_i ||gamma_i||^2 + m_i ||gamma_i||^(2p) + B) requires (`FiniteTimeBackstepping`
  docstring). With d1 = 15.6 and d2 = 28.1 the loops are fast. Taken literally, the printed laws give an
  outer gain of ~3.4 1/s and an inner one of ~1.6 1/s: the "reading of the control laws" table shows that
  version never settling, with a steady-state error two orders of magnitude above the paper's 0.0052 rad,
  so the printed form cannot be what produced the paper's numbers.
- **The comparison method overshoots far more (tens of % instead of ~18 %).** Without virtual-law saturation
  the command filter is started on a virtual control of ~1.8 rad/s (the 0.1 rad initial roll error times
  the outer gain) and the Levant filter with the paper's small gains (rho1 = 5.24, rho2 = 2.12) lets the
  rate command ring; the saturated version never asks for more than 0.3 rad/s. The direction of the
  paper's claim holds, with a larger margin.
- **Steady-state RMS is the same for both backstepping controllers.** Once the virtual law is inside its
  limit the two controllers are the same equations; the remaining error comes from the observer's lag on
  the sinusoidal disturbances (the PI momentum observer estimates a 1 rad/s sinusoid with ~9 % error). The
  paper's 0.0052 vs 0.0068 rad difference cannot come from the virtual-law saturation alone in our
  reading.
- **Saturation.** With tau_bar = 0.8 N m the expert never saturates (its largest command is ~0.6 tau_bar)
  and the comparison method saturates once, in the first instants. No tau_bar above the 0.5 N m
  disturbance makes the expert saturate "only at the initial transient", because its initial command is
  smaller than what the disturbance needs later.
- **m1 sweep.** The virtual-law limit, not m1, sets how fast the initial error is removed, so our
  settling time does not depend on m1; overshoot grows and the steady-state error falls with m1, as in the
  paper.
- **Step test.** The step's peak reference rate (1.25 rad/s) exceeds the 0.3 rad/s virtual-law limit, so
  the expert ramps at the limit: no overshoot, but a larger peak error than the comparison method during
  the ramp. Theorem 1 asks for a limit above the reference rate; we keep one limit for all scenarios and
  report the consequence.
"""


def json_report(res: Results) -> dict[str, Any]:
    """All numbers, the paper's values beside them, and the claims (conventions in the module docstring)."""
    return jsonable({
        "paper": PAPER,
        "title": TITLE,
        "conventions": "SI units as in key names; settling time that never settled = \"inf\"; absent = null",
        "setup": res.setup,
        "simulation": {"scenario": MAIN_SCENARIO, "paper_values": PAPER_SIMULATION, "ours": res.main,
                       "claims": res.claims["simulation"]},
        "m1_sweep": {"scenario": MAIN_SCENARIO, "paper_values": {f"{k:g}": v for k, v in PAPER_M1.items()},
                     "ours": {f"{k:g}": v for k, v in res.sweep.items()}, "claims": res.claims["m1_sweep"]},
        "printed_laws": {"scenario": MAIN_SCENARIO, "ours": res.printed},
        "platform_step": {"scenario": STEP_SCENARIO, "t0_s": res.setup["step_time_s"],
                          "paper_values": PAPER_PLATFORM, "ours": res.step, "claims": res.claims["platform_step"]},
    })


# ----------------------------------------------------------------------------------------------------------
# plots


def _whole_and_first(plt: Any, draw: Callable[[Any, int, float | None], None], ylabel: Callable[[int], str],
                     title: str, legend_extra: Callable[[Any], None] | None = None, tmax: float = 3.0) -> Any:
    """A 3 x 2 figure, one row per axis: the whole run on the left, the first ``tmax`` s on the right.

    ``draw(panel, axis, limit)`` fills one panel (``limit`` None = the whole run); ``legend_extra(panel)``
    may add legend-only entries to the top-left panel before its legend is drawn.
    """
    fig, ax = plt.subplots(3, 2, figsize=(11, 7), sharex="col", gridspec_kw={"width_ratios": [2, 1]})
    for i in range(3):
        for col, limit in enumerate((None, tmax)):
            draw(ax[i, col], i, limit)
            ax[i, col].grid(alpha=0.3)
        ax[i, 0].set_ylabel(ylabel(i))
    if legend_extra is not None:
        legend_extra(ax[0, 0])
    ax[0, 0].legend(loc="upper right")
    ax[0, 0].set_title(title)
    ax[0, 1].set_title(f"first {tmax:g} s")
    ax[-1, 0].set_xlabel("time (s)")
    ax[-1, 1].set_xlabel("time (s)")
    return fig


def plot(res: Results, plot_dir: str | os.PathLike[str]) -> list[str]:
    """Write the PNGs into ``plot_dir`` and return their paths (matplotlib imported here, Agg backend).

    ``paper_attitude.png``, ``paper_tracking_error.png`` (with the settling band), ``paper_torque.png``
    (commanded torque with the tau_bar band), ``paper_disturbance.png`` (d and the two estimates): proposed
    vs literature on ``paper``; ``step_roll.png``: the three controllers on ``paper-step``;
    ``m1_sweep.png``: roll error of the m1 sweep. Angles in rad, torques in N m.
    """
    figures = FigureWriter(plot_dir, dpi=110)
    plt, save = figures.plt, figures.save
    tau_bar = res.setup["torque_limit_Nm"]
    band = res.setup["settling_band_rad"]
    axes_names = ("roll phi", "pitch theta", "yaw psi")
    colors = {"paper": "tab:blue", "literature": "tab:red", "pid": "tab:green"}

    runs = res.runs
    pair = OBSERVER_BASED

    fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for i in range(3):
        ax[i].plot(runs["paper"]["time"], runs["paper"]["reference"][:, i], "k--", lw=1.2, label="reference")
        for name in pair:
            ax[i].plot(runs[name]["time"], runs[name]["attitude"][:, i], color=colors[name], lw=1.0, label=LABELS[name])
        ax[i].set_ylabel(f"{axes_names[i]} (rad)")
        ax[i].grid(alpha=0.3)
    ax[0].legend(loc="upper right")
    ax[0].set_title(f"Paper 000, scenario '{MAIN_SCENARIO}': attitude vs reference")
    ax[-1].set_xlabel("time (s)")
    save(fig, "paper_attitude.png")

    def error_panel(a: Any, i: int, tmax: float | None) -> None:
        for name in pair:
            t, e = runs[name]["time"], runs[name]["tracking_error"][:, i]
            keep = slice(None) if tmax is None else t <= tmax
            a.plot(t[keep], e[keep], color=colors[name], lw=1.0, label=LABELS[name])
        a.axhspan(-band, band, color="0.85", zorder=0, label=f"+-{band:g} rad band")

    save(_whole_and_first(plt, error_panel, lambda i: f"{axes_names[i]} error (rad)", "tracking error, whole run"),
         "paper_tracking_error.png")

    def torque_panel(a: Any, i: int, tmax: float | None) -> None:
        for name in pair:
            t = runs[name]["time"][:-1]
            u = runs[name]["commanded_input"][:, i]
            keep = slice(None) if tmax is None else t <= tmax
            a.step(t[keep], u[keep], where="post", color=colors[name], lw=1.0, label=LABELS[name])
        for s in (-tau_bar, tau_bar):
            a.axhline(s, color="k", ls=":", lw=1.0)

    save(_whole_and_first(plt, torque_panel, lambda i: f"tau_{'xyz'[i]} (N m)",
                          "commanded torque (before saturation), whole run",
                          legend_extra=lambda a: a.plot([], [], "k:", label=f"+-tau_bar = {tau_bar:g} N m")),
         "paper_torque.png")

    fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for i in range(3):
        t = runs["paper"]["time"]
        ax[i].plot(t, runs["paper"]["disturbance"][:, i], "k-", lw=1.5, label="true d")
        for name, ls in zip(pair, ("-", "--")):
            ax[i].plot(runs[name]["estimate_time"], runs[name]["estimate"][:, i], ls, color=colors[name], lw=1.0,
                       label=f"d_hat, {LABELS[name]}")
        ax[i].set_ylabel(f"d_{'xyz'[i]} (N m)")
        ax[i].grid(alpha=0.3)
    ax[0].legend(loc="upper right")
    ax[0].set_title("disturbance and its estimate (the two observers see the same d)")
    ax[-1].set_xlabel("time (s)")
    save(fig, "paper_disturbance.png")

    steps = res.step_runs
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    tmax = 5.0
    t = steps["paper"]["time"]
    keep = t <= tmax
    ax[0].plot(t[keep], steps["paper"]["reference"][keep, 0], "k--", lw=1.2, label="reference")
    for name in CONTROLLERS:
        t = steps[name]["time"]
        keep = t <= tmax
        ax[0].plot(t[keep], steps[name]["attitude"][keep, 0], color=colors[name], lw=1.0, label=LABELS[name])
        tu = t[:-1]
        ku = tu <= tmax
        ax[1].step(tu[ku], steps[name]["commanded_input"][ku, 0], where="post", color=colors[name], lw=1.0)
    for s in (-tau_bar, tau_bar):
        ax[1].axhline(s, color="k", ls=":", lw=1.0)
    ax[0].set_ylabel("roll phi (rad)")
    ax[1].set_ylabel("tau_x commanded (N m)")
    ax[0].legend(loc="lower right")
    ax[0].set_title(f"scenario '{STEP_SCENARIO}': roll step (first {tmax:g} s)")
    ax[-1].set_xlabel("time (s)")
    for a in ax:
        a.grid(alpha=0.3)
    save(fig, "step_roll.png")

    fig, ax = plt.subplots(1, 1, figsize=(9, 4))
    series = [(res.setup["m1_default"], runs["paper"])] + sorted(res.sweep_runs.items())
    for m1, run in sorted(series, key=lambda x: x[0]):
        t = run["time"]
        keep = t <= 3.0
        ax.plot(t[keep], run["tracking_error"][keep, 0], lw=1.0, label=f"m1 = {m1:g}")
    ax.axhspan(-band, band, color="0.85", zorder=0)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("roll error (rad)")
    ax.set_title(f"m1 sweep on '{MAIN_SCENARIO}' (proposed controller), first 3 s")
    ax.legend()
    ax.grid(alpha=0.3)
    save(fig, "m1_sweep.png")
    return figures.written


# ----------------------------------------------------------------------------------------------------------
# entry point


def run(json_path: str | os.PathLike[str] | None = None, plot_dir: str | os.PathLike[str] | None = None,
        markdown_path: str | os.PathLike[str] | None = None) -> int:
    """Run paper 000's reproduction, print the tables, write the requested files; return 0.

    Claims that fail are findings, not errors: the exit code stays 0.
    """
    def terminated(res: Results) -> list[str]:
        everything = ([(f"{MAIN_SCENARIO}/{k}", v) for k, v in res.main.items()]
                      + [(f"{MAIN_SCENARIO}/m1={k:g}", v) for k, v in res.sweep.items()]
                      + [(f"{STEP_SCENARIO}/{k}", v) for k, v in res.step.items()])
        return [f"{k}: {v['termination']}" for k, v in everything if v["termination"]]

    return run_paper(compute, text_report, json_report, markdown_report, plot, json_path=json_path,
                     plot_dir=plot_dir, markdown_path=markdown_path, terminated=terminated)
