"""Reproduction of paper 000: quadrotor attitude tracking with virtual-control-law saturation.

Paper: "Attitude tracking control for quadrotor drones with virtual control law saturation and finite-time
convergence" (an English rewrite; the original was not found). It compares its finite-time
command-filtered backstepping with virtual-control-law saturation (our ``"paper"`` expert,
:class:`baselines.quadrotor_attitude.FiniteTimeBackstepping`) with "a method from literature that does not
consider virtual control law saturation" (our ``"literature"`` controller,
:class:`baselines.quadrotor_attitude.LiteratureBackstepping`). We add our cascaded PID (``"pid"``) as the
baseline every quadrotor user knows; the paper has no PID.

Three experiments, all on ``uavgym/QuadrotorAttitude-v0`` with seed :data:`SEED` (the scenarios are
deterministic, the seed only fixes the env's generator), each controller run exactly as ``env.step`` runs
it (float32 actions, as :func:`uavgym.rollout.rollout`):

1. **Simulation table** (paper, Sec. "Simulation", comparison table): scenario ``"paper"``, the three
   controllers; settling time, roll overshoot, saturation occurrence, steady-state RMS tracking error, and
   the disturbance-observer estimation error.
2. **m1 sweep** (paper, Sec. "Parameter Study and Discussion"): the expert with m1 = 1.5 / 15 / 30, every
   other gain the paper's, on ``"paper"``.
3. **Platform-test analogue** (paper, Sec. "Quadrotor Drone Experimental Platform"): scenario
   ``"paper-step"`` (our reading of the paper's "step-like change in the roll angle": 0.2 rad at t = 1 s),
   the three controllers, with the paper's qualitative observations checked as pass/fail.

Metrics: the env's own (:meth:`uavgym.envs.quadrotor_attitude.QuadrotorAttitudeEnv.episode_metrics`:
``settling_s`` with the paper's band |error| < 0.02 rad on the 3-axis error, from t0 = 0 or the step time;
``overshoot_roll_pct`` scaled by the roll reference's size; ``saturation_pct`` and ``saturation_intervals``;
``ss_rms_rad`` and ``ss_rms_roll_rad`` from the scenario's ``steady_state_from`` = 5 s; ``dist_est_rms_Nm``,
the norm over the axes of the disturbance-estimation error's RMS from 5 s; ``diverged``), under the env's
keys, and ours beside them, from :mod:`uavgym.metrics`:

- ``settling_roll_s``: :func:`uavgym.metrics.settling_time` of the roll error alone;
- ``saturation_first_s`` / ``saturation_last_s``: the first and last saturated instant, and
  ``saturation_initial_transient_only``: every saturated period lies in [t0, t0 + initial transient)
  (true when the input never saturates);
- ``peak_torque_ratio``: max |commanded torque| / tau_bar (> 1: the command was clipped);
- ``input_tv_Nm``: :func:`uavgym.metrics.total_variation` of the applied torque from t0 (how smooth it is);
- ``max_error_after_t0_rad`` and ``ss_max_roll_rad`` (max |roll error| from 5 s);
- ``dist_est_rms_axis_Nm``: :func:`uavgym.metrics.estimation_error_rms` of d_hat - d per axis from 5 s (the
  env's ``dist_est_rms_Nm`` is its norm), and the same relative to the disturbance's own RMS there,
  ``dist_est_rel_pct``.

:data:`TITLES` names each metric in the tables.

The paper's vague words ("no noticeable", "clear") get our thresholds (:class:`Settings`). JSON (``--json``):
SI units as in the key names; an infinite settling time is ``"inf"``; absent quantities (no observer, never
saturated) are null; verdicts are true / false, or null where the paper's wording gives nothing to check.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from baselines.quadrotor_attitude import (
    BacksteppingGains, CascadedPID, FiniteTimeBackstepping, LiteratureBackstepping, PrintedLawBackstepping,
)
from baselines.reproduction.report import (
    TIE_REL, FigureWriter, Probe, Table, claim, claims_table, jsonable, lower, probe, seconds, tie,
)
from baselines.reproduction.runner import Plan, Trajectory, episode_metrics, group
from uavgym import metrics
from uavgym.plants.quadrotor_attitude import AttitudeParams
from uavgym.scenarios.quadrotor_attitude import AttitudeScenario, get_scenario

PAPER = "000"
TITLE = "Quadrotor attitude tracking with virtual-control-law saturation and finite-time convergence"
ENV_ID = "uavgym/QuadrotorAttitude-v0"
SEED = 0
"""Seed of every run (the scenarios used here draw nothing random)."""

CONTROLLERS = ("paper", "literature", "pid")
"""The paper's expert, its comparison method, our PID."""
LABELS = {"paper": "proposed", "literature": "literature", "pid": "PID (ours)"}
OBSERVER_BASED = ("paper", "literature")

MAIN_SCENARIO = "paper"
STEP_SCENARIO = "paper-step"

M1_VALUES = (1.5, 15.0, 30.0)
"""The paper's m1 sweep values (Sec. "Parameter Study and Discussion")."""


@dataclass(frozen=True)
class Settings:
    """Our choices that the claims depend on (the paper gives none of them).

    :param virtual_limit: alpha_bar_d (rad/s), the expert's virtual-law limit (:class:`BacksteppingGains`)
    :param torque_limit: tau_bar (N m per axis), the input saturation (:class:`AttitudeParams`)
    :param initial_attitude: Theta(0) of ``paper`` (rad), at rest
    :param initial_transient: length (s) of the window after t0 we call the "initial transient"
    :param no_overshoot_pct: our threshold for the paper's "no noticeable overshoot" (%)
    :param clear_overshoot_pct: our threshold for the paper's "clear overshoot" (%)
    :param tie: the tie tolerance (:data:`baselines.reproduction.report.TIE_REL`)
    """

    virtual_limit: float = BacksteppingGains().virtual_limit
    torque_limit: float = AttitudeParams().torque_limit
    initial_attitude: tuple[float, float, float] = get_scenario(MAIN_SCENARIO).initial_attitude
    initial_transient: float = 2.0
    no_overshoot_pct: float = 5.0
    clear_overshoot_pct: float = 10.0
    tie: float = TIE_REL


SENSITIVITY: tuple[Probe, ...] = (
    probe("virtual_limit", "virtual-law limit alpha_bar_d (rad/s)", Settings.virtual_limit,
          (2.0, "the reconstruction's proposal")),
    probe("torque_limit", "torque limit tau_bar (N m)", Settings.torque_limit, (1.0, "the reconstruction's proposal")),
    probe("initial_attitude", "initial attitude of `paper` (rad)", Settings.initial_attitude),
    probe("initial_transient", "initial-transient window (s)", Settings.initial_transient),
    probe("no_overshoot_pct", "'no noticeable overshoot' threshold (%)", Settings.no_overshoot_pct),
    probe("clear_overshoot_pct", "'clear overshoot' threshold (%)", Settings.clear_overshoot_pct),
    probe("tie", "tie tolerance (fraction of the larger)", Settings.tie),
)
"""The sensitivity table's probes: half, double, and the value the reconstruction of the paper proposes."""

PAPER_SIMULATION = {
    "settling_s": {"paper": 0.8, "literature": 1.2},
    "overshoot_roll_pct": {"paper": 4.0, "literature": 18.0},
    "saturation": {"paper": "only at initial transient", "literature": "multiple times during transient"},
    "ss_rms_roll_rad": {"paper": 0.0052, "literature": 0.0068},
    "disturbance_estimation": "the observation error converges to near zero rapidly",
}
"""Paper 000, Sec. "Simulation", comparison table ("~0.8 s" is stored as 0.8, and so on) and its text."""

PAPER_M1 = {
    1.5: {"settling_s": 1.5, "overshoot_pct": 2.0, "ss_error_below_rad": 0.01,
          "remark": "Slower response, low gain."},
    15.0: {"settling_s": 0.7, "overshoot_pct": 5.0, "ss_error_below_rad": 0.005,
           "remark": "Good balance of speed and overshoot."},
    30.0: {"settling_s": 0.5, "overshoot_pct": 8.0, "ss_error_below_rad": 0.005,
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


TITLES: dict[str, tuple[str | None, str | None]] = {
    "settling_s": ("Settling time, 3 axes (s)", "Settling 3 axes (s)"),
    "settling_roll_s": ("Settling time, roll only (s)", "Settling roll (s)"),
    "overshoot_roll_pct": ("Max. roll overshoot (%)", "Overshoot (%)"),
    "max_error_after_t0_rad": (None, "Max error (rad)"),
    "saturation_intervals": ("Saturation occurrence", "Sat. intervals"),
    "saturation_pct": ("Saturated time (%)", "Saturated (%)"),
    "saturation_initial_transient_only": ("Saturation only in first {initial_transient_s:g} s", None),
    "peak_torque_ratio": ("Peak commanded torque / tau_bar", "Peak torque / tau_bar"),
    "input_tv_Nm": (None, "Input TV (N m)"),
    "ss_rms_roll_rad": ("Steady-state RMS, roll (rad)", "SS RMS roll (rad)"),
    "ss_rms_rad": ("Steady-state RMS, 3 axes (rad)", None),
}
"""Metric key -> its title as a row of the simulation table and as a column of the other tables (None where
it is not shown so; ``{...}``: a field of the setup)."""


def _scenarios(s: Settings) -> dict[str, AttitudeScenario]:
    main = get_scenario(MAIN_SCENARIO)
    if tuple(main.initial_attitude) != tuple(s.initial_attitude):
        main = replace(main, initial_attitude=tuple(s.initial_attitude))
    return {MAIN_SCENARIO: main, STEP_SCENARIO: get_scenario(STEP_SCENARIO)}


def _gains(s: Settings, m1: float | None = None) -> BacksteppingGains:
    g = BacksteppingGains(virtual_limit=s.virtual_limit)
    return g if m1 is None else replace(g, m1=m1)


def plan(s: Settings, tables: bool = True) -> Plan:
    """The runs: the three controllers on both scenarios, the m1 sweep and the printed laws on ``paper``
    (the PID and the printed laws only with ``tables``: no claim reads them); the observer-based
    controllers record their disturbance estimate."""
    sc = _scenarios(s)
    env = {"params": AttitudeParams(torque_limit=s.torque_limit)}
    est = ("disturbance_estimate",)

    def run(scenario: AttitudeScenario, factory: Callable[..., Any], **kwargs: Any):
        record = est if factory is not CascadedPID else ()
        return group(ENV_ID, scenario, factory, seeds=(SEED,), record=record, exact_inputs=False, env_kwargs=env,
                     **kwargs)

    groups = {}
    for name in (MAIN_SCENARIO, STEP_SCENARIO):
        groups[f"{name}:paper"] = run(sc[name], FiniteTimeBackstepping, gains=_gains(s))
        groups[f"{name}:literature"] = run(sc[name], LiteratureBackstepping)
        if tables:
            groups[f"{name}:pid"] = run(sc[name], CascadedPID)
    for m1 in M1_VALUES:
        groups[f"m1:{m1:g}"] = run(sc[MAIN_SCENARIO], FiniteTimeBackstepping, gains=_gains(s, m1))
    if tables:
        groups["printed"] = run(sc[MAIN_SCENARIO], PrintedLawBackstepping, gains=_gains(s))
    return Plan(groups)


def measure(run: Trajectory, scenario: AttitudeScenario, s: Settings) -> dict[str, Any]:
    """The env's episode metrics of one run, under its keys, and ours (definitions in the module docstring)."""
    out: dict[str, Any] = dict(episode_metrics(ENV_ID, scenario, run, params=AttitudeParams(torque_limit=s.torque_limit)))
    t = np.asarray(run["time"], dtype=float)
    e = np.asarray(run["tracking_error"], dtype=float)
    t0 = float(getattr(scenario.reference, "t_start", 0.0))
    t_in = t[:-1]  # start of each control period, one per input row
    sat_times = t_in[np.any(np.asarray(run["saturated"], dtype=bool), axis=1)]
    steady = t >= scenario.steady_state_from
    out.update({
        "termination": run["termination"],
        "steps": int(run["steps"]),
        "settling_roll_s": metrics.settling_time(t, e[:, 0], t0=t0),
        "saturation_first_s": float(sat_times[0]) if sat_times.size else None,
        "saturation_last_s": float(sat_times[-1]) if sat_times.size else None,
        "saturation_initial_transient_only": bool(np.all((sat_times >= t0) & (sat_times < t0 + s.initial_transient))),
        "peak_torque_ratio": float(np.max(np.abs(run["commanded_input"])) / s.torque_limit),
        "input_tv_Nm": metrics.total_variation(np.asarray(run["applied_input"], dtype=float)[t_in >= t0]),
        "max_error_after_t0_rad": float(np.max(np.abs(e[t >= t0]))),
        "ss_max_roll_rad": float(np.max(np.abs(e[steady, 0]))) if steady.any() else float("inf"),
        "dist_est_rms_axis_Nm": None,
        "dist_est_rel_pct": None,
    })
    if "estimate" in run and steady.any():
        est_t = np.asarray(run["estimate_time"], dtype=float)
        truth = np.asarray(run["disturbance"], dtype=float)[:-1]  # d at the instants the estimate was made
        ss = scenario.steady_state_from
        err = metrics.estimation_error_rms(est_t, run["estimate"], truth, t_from=ss)
        size = metrics.rmse_per_axis(truth[est_t >= ss])
        out["dist_est_rms_axis_Nm"] = [float(v) for v in err]
        out["dist_est_rel_pct"] = [float(100.0 * a / b) if b > 0 else None for a, b in zip(err, size)]
        out["disturbance_rms_Nm"] = [float(v) for v in size]
    return out


@dataclass
class Results:
    """Everything one reproduction produced: the measured numbers, the claims, and the raw runs for plots."""

    settings: Settings
    setup: dict[str, Any]
    main: dict[str, dict[str, Any]]
    sweep: dict[float, dict[str, Any]]
    step: dict[str, dict[str, Any]]
    claims: dict[str, list[dict[str, Any]]]
    printed: dict[str, Any] = field(default_factory=dict)
    runs: dict[str, dict[str, Any]] = field(default_factory=dict)
    sweep_runs: dict[float, dict[str, Any]] = field(default_factory=dict)
    step_runs: dict[str, dict[str, Any]] = field(default_factory=dict)


def assemble(s: Settings, out: Mapping[str, list[Trajectory]]) -> Results:
    """The numbers of every run and the paper's claims checked against them."""
    sc = _scenarios(s)
    main_sc, step_sc = sc[MAIN_SCENARIO], sc[STEP_SCENARIO]
    t_step = float(getattr(step_sc.reference, "t_start", 0.0))
    t_grid = np.arange(main_sc.num_steps + 1) * main_sc.control_period

    def peak_rate(scenario: AttitudeScenario) -> float:
        """max over the run of abs(dTheta_d/dt) (rad/s): W = I at zero attitude, so this is Theorem 1's
        lower bound on alpha_bar_d for a roll-only reference."""
        return float(np.max(np.abs(scenario.reference(t_grid)[:, 1, :])))

    runs = {name: out[f"{MAIN_SCENARIO}:{name}"][0] for name in CONTROLLERS if f"{MAIN_SCENARIO}:{name}" in out}
    main = {name: measure(run, main_sc, s) for name, run in runs.items()}
    sweep_runs = {m1: out[f"m1:{m1:g}"][0] for m1 in M1_VALUES}
    sweep = {m1: measure(run, main_sc, s) for m1, run in sweep_runs.items()}
    step_runs = {name: out[f"{STEP_SCENARIO}:{name}"][0] for name in CONTROLLERS if f"{STEP_SCENARIO}:{name}" in out}
    step = {name: measure(run, step_sc, s) for name, run in step_runs.items()}
    setup = {
        "env_id": ENV_ID,
        "seed": SEED,
        "scenarios": {MAIN_SCENARIO: main_sc.description, STEP_SCENARIO: step_sc.description},
        "duration_s": main_sc.duration,
        "control_period_s": main_sc.control_period,
        "torque_limit_Nm": s.torque_limit,
        "virtual_limit_rad_s": s.virtual_limit,
        "initial_attitude_rad": list(main_sc.initial_attitude),
        "initial_rate_rad_s": list(main_sc.initial_rate),
        "m1_default": BacksteppingGains().m1,
        "settling_band_rad": metrics.SETTLING_BAND,
        "overshoot_scale_rad": float(main_sc.reference.scale()[0]),
        "steady_state_from_s": main_sc.steady_state_from,
        "initial_transient_s": s.initial_transient,
        "step_time_s": t_step,
        "no_overshoot_threshold_pct": s.no_overshoot_pct,
        "clear_overshoot_threshold_pct": s.clear_overshoot_pct,
        "tie_relative": s.tie,
        "peak_reference_rate_rad_s": {MAIN_SCENARIO: peak_rate(main_sc), STEP_SCENARIO: peak_rate(step_sc)},
    }

    def pair(a: str, b: str, x: float, y: float, unit: str) -> str:
        """``"a vs b unit"``, flagged when the two numbers tie."""
        return f"{a} vs {b} {unit}".rstrip() + (f" (tie within {100 * s.tie:g} %)" if tie(x, y, s.tie) else "")

    def increasing(values: Sequence[float]) -> bool:
        """Each value higher than the one before, by more than a tie."""
        return all(lower(a, b, s.tie) for a, b in zip(values, values[1:]))

    p, lit = main["paper"], main["literature"]
    main_claims = [
        claim("proposed settles faster than literature (3 axes)", "~0.8 s vs ~1.2 s",
              pair(seconds(p["settling_s"]), seconds(lit["settling_s"]), p["settling_s"], lit["settling_s"], "s"),
              lower(p["settling_s"], lit["settling_s"], s.tie)),
        claim("proposed overshoots less than literature (roll)", "~4 % vs ~18 %",
              pair(f"{p['overshoot_roll_pct']:.1f}", f"{lit['overshoot_roll_pct']:.1f}", p["overshoot_roll_pct"],
                   lit["overshoot_roll_pct"], "%"),
              lower(p["overshoot_roll_pct"], lit["overshoot_roll_pct"], s.tie)),
        claim(f"proposed: saturation only in the initial transient (first {s.initial_transient:g} s)",
              "only at initial transient", _saturation_summary(p), p["saturation_initial_transient_only"]),
        claim("literature: saturates multiple times (>= 2 intervals)", "multiple times during transient",
              _saturation_summary(lit), lit["saturation_intervals"] >= 2),
        claim("proposed has the lower steady-state RMS (roll)", "0.0052 vs 0.0068 rad",
              pair(_rad(p["ss_rms_roll_rad"]), _rad(lit["ss_rms_roll_rad"]), p["ss_rms_roll_rad"],
                   lit["ss_rms_roll_rad"], "rad"),
              lower(p["ss_rms_roll_rad"], lit["ss_rms_roll_rad"], s.tie)),
        claim("disturbance-estimation error converges to near zero", "near zero, rapidly",
              "rel. RMS after {:g} s: {}".format(
                  main_sc.steady_state_from, ", ".join(f"{v:.1f} %" for v in p["dist_est_rel_pct"] or [])
                  or "none (the run ended before)"),
              None),
    ]

    settle = [sweep[m1]["settling_s"] for m1 in M1_VALUES]
    over = [sweep[m1]["overshoot_roll_pct"] for m1 in M1_VALUES]
    sweep_claims = [
        claim(f"m1 = {m1:g}: steady-state error < {PAPER_M1[m1]['ss_error_below_rad']:g} rad "
              f"(max abs roll error after {main_sc.steady_state_from:g} s)",
              f"< {PAPER_M1[m1]['ss_error_below_rad']:g} rad", f"{_rad(sweep[m1]['ss_max_roll_rad'])} rad",
              sweep[m1]["ss_max_roll_rad"] < PAPER_M1[m1]["ss_error_below_rad"])
        for m1 in M1_VALUES
    ] + [
        claim("larger m1 -> faster settling (3 axes)", "~1.5 > ~0.7 > ~0.5 s",
              ", ".join(seconds(v) for v in settle) + " s", increasing(settle[::-1])),
        claim("larger m1 -> more overshoot (roll)", "~2 < ~5 < ~8 %",
              ", ".join(f"{v:.1f}" for v in over) + " %", increasing(over)),
    ]

    sp, sl = step["paper"], step["literature"]
    step_claims = [
        claim(f"proposed: no noticeable overshoot (< {s.no_overshoot_pct:g} %, our threshold)", "none noticeable",
              f"{sp['overshoot_roll_pct']:.1f} %", sp["overshoot_roll_pct"] < s.no_overshoot_pct),
        claim(f"baseline (literature): clear overshoot (> {s.clear_overshoot_pct:g} %, our threshold)", "clear",
              f"{sl['overshoot_roll_pct']:.1f} %", sl["overshoot_roll_pct"] > s.clear_overshoot_pct),
        claim("proposed: errors within a smaller bound (max error after the step)", "smaller bound",
              pair(_rad(sp["max_error_after_t0_rad"]), _rad(sl["max_error_after_t0_rad"]),
                   sp["max_error_after_t0_rad"], sl["max_error_after_t0_rad"], "rad"),
              lower(sp["max_error_after_t0_rad"], sl["max_error_after_t0_rad"], s.tie)),
        claim("proposed: input less often at the saturation limit", "less often",
              pair(f"{sp['saturation_pct']:.2f}", f"{sl['saturation_pct']:.2f}", sp["saturation_pct"],
                   sl["saturation_pct"], "% of time"),
              lower(sp["saturation_pct"], sl["saturation_pct"], s.tie)),
        claim("proposed: smoother input (total variation after the step, our measure)", "smoother",
              pair(f"{sp['input_tv_Nm']:.2f}", f"{sl['input_tv_Nm']:.2f}", sp["input_tv_Nm"], sl["input_tv_Nm"], "N m"),
              lower(sp["input_tv_Nm"], sl["input_tv_Nm"], s.tie)),
    ]
    printed = measure(out["printed"][0], main_sc, s) if "printed" in out else {}
    return Results(s, setup, main, sweep, step, {"simulation": main_claims, "m1_sweep": sweep_claims,
                                                 "platform_step": step_claims},
                   printed=printed, runs=runs, sweep_runs=sweep_runs, step_runs=step_runs)


def claims(res: Results) -> dict[str, list[dict[str, Any]]]:
    """The checked claims by section."""
    return res.claims


# ----------------------------------------------------------------------------------------------------------
# formatting


def _rad(x: float) -> str:
    return f"{x:.4f}"


def _diff(ours: float, paper: float, digits: int) -> str:
    """``ours - paper`` and the relative difference in % of the paper's value."""
    if math.isinf(ours):
        return "inf"
    return f"{ours - paper:+.{digits}f} ({100.0 * (ours - paper) / paper:+.0f} %)"


def _settles(x: float) -> str:
    return "never settling" if math.isinf(x) else f"settling in {x:.2f} s"


def _saturation_summary(m: dict[str, Any]) -> str:
    n = m["saturation_intervals"]
    if n == 0:
        return "never saturated"
    word = "interval" if n == 1 else "intervals"
    return f"{n:.0f} {word} in {m['saturation_first_s']:.2f}-{m['saturation_last_s']:.2f} s"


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
    setup = res.setup
    none = "-"

    def rows_for(key: str, fmt: Callable[[Any], str], paper: dict[str, Any] | None,
                 digits: int | None, approx: bool = True) -> list[list[str]]:
        """One row per controller, titled :data:`TITLES` ``[key]``; ``paper`` holds the paper's value per
        controller ("~" if ``approx``)."""
        label = TITLES[key][0].format(**setup)
        rows = []
        for i, name in enumerate(CONTROLLERS):
            ours = m[name][key]
            pv = paper.get(name) if paper else None
            pcell = none if pv is None else (pv if isinstance(pv, str) else f"{'~' if approx else ''}{pv:g}")
            dcell = _diff(ours, pv, digits) if (digits is not None and isinstance(pv, (int, float))) else ""
            rows.append([label if i == 0 else "", LABELS[name], pcell, fmt(ours), dcell])
        return rows

    sim_rows: list[list[str]] = []
    sim_rows += rows_for("settling_s", seconds, ps["settling_s"], 2)
    sim_rows += rows_for("settling_roll_s", seconds, ps["settling_s"], 2)
    sim_rows += rows_for("overshoot_roll_pct", lambda v: f"{v:.1f}",
                         ps["overshoot_roll_pct"], 1)
    sim_rows += rows_for("saturation_intervals", lambda v: "", ps["saturation"], None)
    for row, name in zip(sim_rows[-3:], CONTROLLERS):
        row[3] = _saturation_summary(m[name])
    sim_rows += rows_for("saturation_pct", lambda v: f"{v:.2f}", None, None)
    sim_rows += rows_for("saturation_initial_transient_only", lambda v: "yes" if v else "no", None, None)
    sim_rows += rows_for("peak_torque_ratio", lambda v: f"{v:.2f}", None, None)
    sim_rows += rows_for("ss_rms_roll_rad", _rad,
                         ps["ss_rms_roll_rad"], 4, approx=False)
    sim_rows += rows_for("ss_rms_rad", _rad, None, None)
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
            err = m[name]["dist_est_rms_axis_Nm"][axis]
            rel = m[name]["dist_est_rel_pct"][axis]
            row.append(f"{err:.4f} ({rel:.1f} %)")
        do_rows.append(row)
    do = Table(
        f"Paper 000, disturbance observer: RMS of d_hat - d for t >= {setup['steady_state_from_s']:g} s",
        ["Axis", "RMS of d (N m)", "proposed (N m, rel.)", "literature (N m, rel.)"],
        do_rows,
        notes=[f"Paper: \"{ps['disturbance_estimation']}\" (no number given)."],
    )

    sweep_rows = []
    paper_default = {"settling_s": ps["settling_s"]["paper"],
                     "overshoot_pct": ps["overshoot_roll_pct"]["paper"]}
    entries = sorted([(m1, PAPER_M1[m1], res.sweep[m1]) for m1 in M1_VALUES]
                     + [(setup["m1_default"], paper_default, m["paper"])], key=lambda x: x[0])
    for m1, pv, ours in entries:
        bound = pv.get("ss_error_below_rad")
        sweep_rows.append([
            f"{m1:g}" + (" (paper's gain)" if m1 == setup["m1_default"] else ""),
            f"~{pv['settling_s']:g}", seconds(ours["settling_s"]),
            _diff(ours["settling_s"], pv["settling_s"], 2),
            f"~{pv['overshoot_pct']:g}", f"{ours['overshoot_roll_pct']:.1f}",
            _diff(ours["overshoot_roll_pct"], pv["overshoot_pct"], 1),
            f"< {bound:g}" if bound is not None else "0.0052 (RMS)",
            _rad(ours["ss_rms_roll_rad"]), _rad(ours["ss_max_roll_rad"]),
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

    step_columns: list[tuple[str, Callable[[Any], str]]] = [
        ("settling_s", seconds), ("settling_roll_s", seconds), ("overshoot_roll_pct", lambda v: f"{v:.1f}"),
        ("max_error_after_t0_rad", _rad), ("saturation_pct", lambda v: f"{v:.2f}"),
        ("saturation_intervals", lambda v: f"{v:.0f}"), ("peak_torque_ratio", lambda v: f"{v:.2f}"),
        ("input_tv_Nm", lambda v: f"{v:.2f}"), ("ss_rms_roll_rad", _rad),
    ]
    step_rows = [[LABELS[name]] + [fmt(res.step[name][key]) for key, fmt in step_columns] for name in CONTROLLERS]
    step = Table(
        f"Paper 000, platform-test analogue: scenario '{STEP_SCENARIO}' (roll step of "
        f"{get_scenario(STEP_SCENARIO).reference.scale()[0]:g} rad at t0 = {setup['step_time_s']:g} s)",
        ["Method"] + [TITLES[key][1] for key, _ in step_columns],
        step_rows,
        notes=["Settling and overshoot counted from t0; max error and input total variation (TV) over t >= t0. "
               "The paper reports this experiment only qualitatively (claims below).",
               _rate_note(setup, STEP_SCENARIO)],
    )
    reading = Table(
        f"Paper 000, reading of the control laws: scenario '{MAIN_SCENARIO}'",
        ["Control laws"] + [TITLES[key][1] for key in ("settling_s", "overshoot_roll_pct", "ss_rms_roll_rad")]
        + ["Paper SS RMS (rad)"],
        [[label, seconds(r["settling_s"]), f"{r['overshoot_roll_pct']:.1f}", _rad(r["ss_rms_roll_rad"]),
          _rad(ps["ss_rms_roll_rad"]["paper"])]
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


def setup_lines(res: Results) -> list[str]:
    """The setup bullets of the report."""
    s = res.setup
    return [
        f"env {s['env_id']}, seed {s['seed']}, {s['duration_s']:g} s at a {1000 * s['control_period_s']:g} ms "
        "control period",
        f"our choices (the paper gives none): tau_bar = {s['torque_limit_Nm']:g} N m per axis, "
        f"virtual-law limit alpha_bar_d = {s['virtual_limit_rad_s']:g} rad/s, "
        f"initial attitude {s['initial_attitude_rad']} rad at rest; "
        f"step scenario: our reading of the platform test",
        "proposed = finite-time command-filtered backstepping with virtual-law saturation; literature = the same "
        "without it (our reading of the paper's unnamed comparison method, docs/MODELS.md); PID = our cascaded PID",
        "metric definitions: module docstring of `baselines/reproduction/paper000.py` (the paper gives only the "
        "settling band)",
    ]


def discussion(res: Results) -> str:
    """Where ours differs from the paper, with the numbers of this run."""
    g, s, m, ps = BacksteppingGains(), res.setup, res.main, PAPER_SIMULATION
    p, lit, pr = m["paper"], m["literature"], res.printed
    z0 = abs(s["initial_attitude_rad"][0])
    alpha0 = g.d1 * z0 + g.m1 * z0 ** (2 * g.p - 1)  # |alpha_d(0)| of the unsaturated virtual law, roll
    t = res.runs["paper"]["time"][:-1]
    u = np.abs(res.runs["paper"]["commanded_input"])
    early = float(np.max(u[t < s["initial_transient_s"]]))
    late = float(np.max(u[t >= s["initial_transient_s"]]))
    d_amp = float(np.max(np.abs(get_scenario(MAIN_SCENARIO).disturbance.amplitude)))
    settle = ", ".join(seconds(res.sweep[m1]["settling_s"]) for m1 in M1_VALUES)
    step_rate = s["peak_reference_rate_rad_s"][STEP_SCENARIO]
    return f"""
### Where ours differs from the paper, and why we think so

- **The paper is a rewrite without an initial state, tau_bar, virtual-law limit or comparison method.**
  All four are our choices (above), so absolute settling times and overshoots are not expected to match;
  the comparisons between methods are what we check, and the sensitivity table shows which verdicts
  depend on our values.
- **Settling is faster than the paper's ~{ps['settling_s']['paper']:g} s / ~{ps['settling_s']['literature']:g} s.**
  We read the gains so that d1, d2 are the linear gains of the compensated errors, which is what the
  paper's own Lyapunov bound (V2_dot <= -sum d_i ||gamma_i||^2 + m_i ||gamma_i||^(2p) + B) requires
  (`FiniteTimeBackstepping` docstring). With d1 = {g.d1:g} and d2 = {g.d2:g} the loops are fast. Taken
  literally, the printed laws have the linear gains m1 + 1 = {g.m1 + 1:.2f} 1/s (outer) and m2 + 1 =
  {g.m2 + 1:.2f} 1/s (inner) at p -> 1: the "reading of the control laws" table shows that version
  {_settles(pr['settling_s'])}, with a steady-state roll RMS of {_rad(pr['ss_rms_roll_rad'])} rad,
  {pr['ss_rms_roll_rad'] / ps['ss_rms_roll_rad']['paper']:.0f} times the paper's {ps['ss_rms_roll_rad']['paper']:g} rad,
  so the printed form cannot be what produced the paper's numbers.
- **The comparison method overshoots more ({lit['overshoot_roll_pct']:.1f} % against the paper's
  ~{ps['overshoot_roll_pct']['literature']:g} %).** Without virtual-law saturation the command filter starts on a
  roll virtual control of d1 z + m1 z^(2p-1) = {alpha0:.2f} rad/s (z = {z0:g} rad, the initial roll error), and
  the Levant filter with the paper's small gains (rho1 = {g.rho1:g}, rho2 = {g.rho2:g}) lets the rate command
  ring; the saturated version never asks for more than alpha_bar_d = {s['virtual_limit_rad_s']:g} rad/s. The
  direction of the paper's claim holds here; the sensitivity table shows for which alpha_bar_d it does.
- **Steady-state RMS is the same for both backstepping controllers** ({_rad(p['ss_rms_roll_rad'])} vs
  {_rad(lit['ss_rms_roll_rad'])} rad). Once the virtual law is inside its limit the two controllers are the
  same equations; the remaining error comes from the observer's lag on the sinusoidal disturbances (the PI
  momentum observer's estimation error is {p['dist_est_rel_pct'][0]:.1f} % of the 1 rad/s roll disturbance's
  RMS). The paper's {ps['ss_rms_roll_rad']['paper']:g} vs {ps['ss_rms_roll_rad']['literature']:g} rad difference
  cannot come from the virtual-law saturation alone in our reading.
- **Saturation.** With tau_bar = {s['torque_limit_Nm']:g} N m the expert's largest command is
  {p['peak_torque_ratio']:.2f} tau_bar, and the comparison method saturates in {_saturation_summary(lit)}.
  The expert's largest command in the first {s['initial_transient_s']:g} s ({early:.3f} N m) is
  {"no larger than" if early <= late or tie(early, late, s['tie_relative']) else "larger than"} its largest later one
  ({late:.3f} N m): against the {d_amp:g} N m disturbance its command is set by the disturbance, not by the
  initial error, so a tau_bar that clips its transient clips it later too, and "saturation only in the
  initial transient" holds only where it never saturates (the tau_bar rows of the sensitivity table).
- **m1 sweep.** The virtual-law limit, not m1, sets how fast the initial error is removed, so our
  settling time does not depend on m1 ({settle} s for m1 = {", ".join(f"{v:g}" for v in M1_VALUES)}); overshoot
  grows and the steady-state error falls with m1, as in the paper.
- **Step test.** The step's peak reference rate ({step_rate:.2f} rad/s) exceeds alpha_bar_d =
  {s['virtual_limit_rad_s']:g} rad/s, so the expert ramps at the limit: overshoot
  {res.step['paper']['overshoot_roll_pct']:.1f} %, but a larger peak error than the comparison method during the
  ramp. Theorem 1 asks for a limit above the reference rate; we keep one limit for all scenarios and report
  the consequence.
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


def terminated(res: Results) -> list[str]:
    """``"scenario/controller: reason"`` for every run that ended early."""
    everything = ([(f"{MAIN_SCENARIO}/{k}", v) for k, v in res.main.items()]
                  + [(f"{MAIN_SCENARIO}/m1={k:g}", v) for k, v in res.sweep.items()]
                  + [(f"{STEP_SCENARIO}/{k}", v) for k, v in res.step.items()])
    return [f"{k}: {v['termination']}" for k, v in everything if v["termination"]]
