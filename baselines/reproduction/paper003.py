"""Reproduction of paper 003: NPBSSM quadrotor trajectory tracking (Table 1 and the convergence claim).

Paper: "Non-singular predefined-time backstepping sliding mode trajectory tracking control for quadrotor
UAVs" (an English rewrite; the original was not found). It compares its NPBSSM with ITBSSM, ABS, EVBSSM and
CLBS (:mod:`baselines.quadrotor_trajectory`; the paper gives no equations for the four rivals, ours are standard
published forms, cited in their docstrings).

Two experiments on ``uavgym/QuadrotorTrajectory-v0`` with seed :data:`SEED` (both scenarios are
deterministic; the five controllers of a scenario run as one batch of the env's vector env, each exactly as
``env.step`` runs it, float32 actions included):

1. **Table 1** (scenario ``paper``, with the lumped disturbance): RMSE_x, RMSE_y, RMSE_z, RMSE_psi and
   SDTE of the five controllers, exactly as the paper defines them: the env's ``rmse_x_m``, ...,
   ``sdte_m`` (:meth:`uavgym.envs.quadrotor_trajectory.QuadrotorTrajectoryEnv.episode_metrics`, i.e.
   :func:`uavgym.metrics.rmse_per_axis` and :func:`uavgym.metrics.sdte`) over the samples from the window
   start of :class:`Settings` (our reading: the paper's predefined-time bound 2 T_c = 6 s; the paper's own
   numbers cannot include its 5.4 m initial z error). The whole-run values are printed too.
2. **Convergence** (scenario ``paper-nominal``, the paper's "normal conditions"): the settling time of every
   position error into the band of :class:`Settings` (:func:`uavgym.metrics.settling_time`; the env's
   ``settling_s`` uses the same 0.05 m), and the overshoot per axis = the largest error past zero after the
   first zero crossing, divided by that axis's initial error (:func:`uavgym.metrics.overshoot`), in %. The
   paper claims NPBSSM "converges within 2 s without overshoot, while others exhibit slower convergence or
   overshoot"; "no overshoot" is below our threshold.

JSON: SI units in key names, ``"inf"`` for a run that never converged, null for absent values.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from typing import Any, Mapping

import numpy as np

from baselines.quadrotor_trajectory import ABS, CLBS, EVBSSM, ITBSSM, NPBSSM, BacksteppingGains6, NPBSSMGains
from baselines.reproduction.report import (
    TIE_REL, FigureWriter, Probe, Table, claim, claims_table, jsonable, lower, probe, seconds,
)
from baselines.reproduction.runner import Plan, Trajectory, episode_metrics, group
from uavgym import metrics
from uavgym.envs.quadrotor_trajectory import CONVERGENCE_BAND
from uavgym.plants.quadrotor_trajectory import QuadrotorParams
from uavgym.scenarios.quadrotor_trajectory import get_scenario

PAPER = "003"
TITLE = "Non-singular predefined-time backstepping sliding mode (NPBSSM) trajectory tracking of a quadrotor"
ENV_ID = "uavgym/QuadrotorTrajectory-v0"
SEED = 0
"""Seed of every run (the scenarios used here draw nothing random)."""

CONTROLLERS = ("itbssm", "abs", "evbssm", "clbs", "paper")
"""In the paper's Table-1 order (``"paper"`` is NPBSSM)."""
FACTORIES = {"itbssm": ITBSSM, "abs": ABS, "evbssm": EVBSSM, "clbs": CLBS, "paper": NPBSSM}
LABELS = {"itbssm": "ITBSSM", "abs": "ABS", "evbssm": "EVBSSM", "clbs": "CLBS", "paper": "NPBSSM"}

MAIN_SCENARIO = "paper"
NOMINAL_SCENARIO = "paper-nominal"
CLAIMED_CONVERGENCE_S = 2.0

COLUMNS = ("rmse_x_m", "rmse_y_m", "rmse_z_m", "rmse_psi_rad", "sdte_m")
COLUMN_LABELS = {"rmse_x_m": "RMSE_x (m)", "rmse_y_m": "RMSE_y (m)", "rmse_z_m": "RMSE_z (m)",
                 "rmse_psi_rad": "RMSE_psi (rad)", "sdte_m": "SDTE (m)"}

PAPER_TABLE1 = {
    "itbssm": (0.0815, 0.0742, 0.0658, 0.0151, 0.1027),
    "abs": (0.3311, 0.2648, 0.2372, 0.0232, 0.2789),
    "evbssm": (0.2072, 0.1986, 0.1989, 0.0280, 0.2109),
    "clbs": (0.0649, 0.0549, 0.0676, 0.0297, 0.1053),
    "paper": (0.0498, 0.0420, 0.0498, 0.0135, 0.0807),
}
"""Paper 003, Table 1 (under the lumped disturbance): RMSE_x, RMSE_y, RMSE_z, RMSE_psi, SDTE."""

PAPER_CLAIMS = {
    "convergence": "NPBSSM achieves convergence within 2 s without overshoot, while others exhibit slower "
                   "convergence or overshoot",
    "reduction": "NPBSSM reduces RMSE by 10.0-84.9% and SDTE by 21.4-71.1% compared to other methods",
}


@dataclass(frozen=True)
class Settings:
    """Our choices that the claims depend on (the paper gives none of them).

    :param window_from: start (s) of the Table-1 window (our reading: 2 T_c with the paper's T_c = 3 s)
    :param band: the settling band of every position error (m)
    :param thrust_max: the rotor thrust limit of ``paper-nominal``, the convergence runs (N; the paper's
        simulation has none; ``paper`` keeps ours)
    :param no_overshoot_pct: our threshold for the paper's "without overshoot" (%)
    :param tie: the tie tolerance (:data:`baselines.reproduction.report.TIE_REL`)
    """

    window_from: float = get_scenario(MAIN_SCENARIO).steady_state_from
    band: float = CONVERGENCE_BAND
    thrust_max: float = QuadrotorParams().thrust_max
    no_overshoot_pct: float = 5.0
    tie: float = TIE_REL


SENSITIVITY: tuple[Probe, ...] = (
    probe("window_from", "Table-1 window start (s)", Settings.window_from),
    probe("band", "settling band (m)", Settings.band),
    probe("thrust_max", "rotor thrust limit of `paper-nominal` (N)", Settings.thrust_max, half=False,
          note="half (5 N, barely above the 4.9 N hover thrust) and `paper` not rerun (run time)"),
    probe("no_overshoot_pct", "'without overshoot' threshold (%)", Settings.no_overshoot_pct),
    probe("tie", "tie tolerance (fraction of the larger)", Settings.tie),
)
"""The sensitivity table's probes. L_tau (ours 0.0245 m, a reconstruction proposes 0.01 m) is not probed
(run time)."""


# ----------------------------------------------------------------------------------------------------------
# running and measuring


def _params(s: Settings, scenario: str) -> QuadrotorParams:
    """The plant of ``scenario``: ours, with the settings' thrust limit on ``paper-nominal``."""
    return replace(QuadrotorParams(), thrust_max=s.thrust_max) if scenario == NOMINAL_SCENARIO else QuadrotorParams()


def plan(s: Settings, tables: bool = True) -> Plan:
    """The five controllers on ``paper`` (recording NPBSSM's disturbance estimate) and on ``paper-nominal``.
    Every run feeds a claim, so ``tables`` (False for the sensitivity reruns) drops nothing."""
    groups = {}
    for name in (MAIN_SCENARIO, NOMINAL_SCENARIO):
        env = {"params": _params(s, name)}
        for k in CONTROLLERS:
            record = ("disturbance_estimate",) if k == "paper" and name == MAIN_SCENARIO else ()
            groups[f"{name}:{k}"] = group(ENV_ID, get_scenario(name), FACTORIES[k], record=record, exact_inputs=False,
                                          env_kwargs=env)
    return Plan(groups)


def table1_metrics(run: Trajectory, t_from: float, params: QuadrotorParams) -> dict[str, float]:
    """RMSE_x, RMSE_y, RMSE_z, RMSE_psi and SDTE (paper 003's definitions: the env's episode metrics) over
    t >= ``t_from`` (inf for a terminated run)."""
    window = replace(get_scenario(MAIN_SCENARIO), steady_state_from=t_from)
    m = episode_metrics(ENV_ID, window, run, params=params)
    return {k: float(m[k]) for k in COLUMNS}


def convergence_metrics(run: Trajectory, band: float) -> dict[str, Any]:
    """Settling time (s) and per-axis overshoot (%) of one run (definitions in the module docstring)."""
    t, e = np.asarray(run["time"]), np.asarray(run["tracking_error"])
    over = {}
    for i, axis in enumerate("xyz"):
        e0 = abs(float(e[0, i]))
        over[axis] = 100.0 * metrics.overshoot(t, e[:, i], e0, band=band) if e0 >= band else 0.0
    return {
        "termination": run["termination"],
        "settling_s": metrics.settling_time(t, e[:, :3], band=band),
        "overshoot_pct": over,
        "overshoot_max_pct": max(over.values()),
        "initial_error_m": [float(v) for v in e[0, :3]],
        "peak_thrust_N": float(np.max(run["commanded_input"])),
        "saturation_pct": 100.0 * metrics.saturation_occurrence(run["saturated"]).fraction,
    }


@dataclass
class Results:
    settings: Settings
    setup: dict[str, Any]
    table1: dict[str, dict[str, float]]
    whole_run: dict[str, dict[str, float]]
    convergence: dict[str, dict[str, Any]]
    observer: dict[str, Any]
    best: dict[str, dict[str, Any]]
    claims: dict[str, list[dict[str, Any]]]
    runs: dict[str, dict[str, Any]]
    nominal_runs: dict[str, dict[str, Any]]


def assemble(s: Settings, out: Mapping[str, list[Trajectory]]) -> Results:
    """The numbers of every run and the paper's claims checked against them."""
    params = _params(s, MAIN_SCENARIO)
    runs = {n: out[f"{MAIN_SCENARIO}:{n}"][0] for n in CONTROLLERS}
    nominal = {n: out[f"{NOMINAL_SCENARIO}:{n}"][0] for n in CONTROLLERS}
    table1 = {n: table1_metrics(r, s.window_from, params) for n, r in runs.items()}
    whole = {n: table1_metrics(r, 0.0, params) for n, r in runs.items()}
    conv = {n: convergence_metrics(r, s.band) for n, r in nominal.items()}

    best: dict[str, dict[str, Any]] = {}
    for col in COLUMNS:
        ours = {n: table1[n][col] for n in CONTROLLERS}
        winner = min(ours, key=ours.get)
        others = [ours[n] for n in CONTROLLERS if n != "paper"]
        paper_col = {n: PAPER_TABLE1[n][COLUMNS.index(col)] for n in CONTROLLERS}
        best[col] = {"best_ours": winner, "best_paper": min(paper_col, key=paper_col.get),
                     "npbssm_best_ours": all(lower(ours["paper"], o, s.tie) for o in others),
                     "npbssm_rank_ours": 1 + sum(v < ours["paper"] for v in others)}

    # disturbance observer (NPBSSM): RMS of D_hat - D on the translational channels, in the window
    r = runs["paper"]
    observer: dict[str, Any] = {"estimation_rms": None, "disturbance_rms": None}
    te = r.get("estimate_time")
    if te is not None and np.any(te >= s.window_from):
        err = metrics.estimation_error_rms(te, r["estimate"][:, :3], r["disturbance"][:-1, :3], s.window_from)
        d_rms = metrics.rmse_per_axis(r["disturbance"][:-1][te >= s.window_from, :3])
        observer = {"estimation_rms": [float(v) for v in err], "disturbance_rms": [float(v) for v in d_rms]}

    sc = get_scenario(MAIN_SCENARIO)
    setup = {
        "env_id": ENV_ID, "seed": SEED, "duration_s": sc.duration, "control_period_s": sc.control_period,
        "window_from_s": s.window_from, "convergence_band_m": s.band, "thrust_max_N": s.thrust_max,
        "drag_coefficient_m": QuadrotorParams().drag_coefficient, "no_overshoot_threshold_pct": s.no_overshoot_pct,
        "initial_position_m": list(sc.initial_position), "initial_attitude_rad": list(sc.initial_attitude),
        "tie_relative": s.tie,
    }

    claims_t1 = []
    for col in COLUMNS:
        b = best[col]
        claims_t1.append(claim(f"NPBSSM has the lowest {COLUMN_LABELS[col]}", "yes (Table 1)",
                               f"best: {LABELS[b['best_ours']]}; NPBSSM rank {b['npbssm_rank_ours']} of 5",
                               b["npbssm_best_ours"]))
    reductions_rmse, reductions_sdte = [], []
    for n in CONTROLLERS:
        if n == "paper":
            continue
        for col in COLUMNS[:4]:
            reductions_rmse.append(100.0 * (1.0 - table1["paper"][col] / table1[n][col]))
        reductions_sdte.append(100.0 * (1.0 - table1["paper"]["sdte_m"] / table1[n]["sdte_m"]))
    claims_t1.append(claim("NPBSSM reduces every RMSE against every rival", "by 10.0-84.9 %",
                           f"{min(reductions_rmse):+.1f} to {max(reductions_rmse):+.1f} %",
                           min(reductions_rmse) > 0))
    claims_t1.append(claim("NPBSSM reduces SDTE against every rival", "by 21.4-71.1 %",
                           f"{min(reductions_sdte):+.1f} to {max(reductions_sdte):+.1f} %",
                           min(reductions_sdte) > 0))

    cp = conv["paper"]
    others = [conv[n] for n in CONTROLLERS if n != "paper"]
    claims_conv = [
        claim(f"NPBSSM converges within {CLAIMED_CONVERGENCE_S:g} s (band {s.band:g} m)", "within 2 s",
              seconds(cp["settling_s"]) + " s", cp["settling_s"] <= CLAIMED_CONVERGENCE_S),
        claim(f"NPBSSM without overshoot (< {s.no_overshoot_pct:g} %, our threshold)", "no overshoot",
              f"{cp['overshoot_max_pct']:.1f} %", cp["overshoot_max_pct"] < s.no_overshoot_pct),
        claim("every rival converges slower or overshoots more than NPBSSM", "others slower or overshoot",
              ", ".join(f"{LABELS[n]} {seconds(conv[n]['settling_s'])} s / {conv[n]['overshoot_max_pct']:.0f} %"
                        for n in CONTROLLERS if n != "paper"),
              all(lower(cp["settling_s"], o["settling_s"], s.tie) or lower(cp["overshoot_max_pct"], o["overshoot_max_pct"], s.tie)
                  for o in others)),
    ]
    return Results(s, setup, table1, whole, conv, observer, best,
                   {"table1": claims_t1, "convergence": claims_conv}, runs, nominal)


def claims(res: Results) -> dict[str, list[dict[str, Any]]]:
    """The checked claims by experiment."""
    return res.claims


# ----------------------------------------------------------------------------------------------------------
# formatting


def _v(x: float) -> str:
    return "inf" if math.isinf(x) else f"{x:.4f}"


def tables(res: Results) -> list[Table]:
    rows = []
    for n in CONTROLLERS:
        rows.append([LABELS[n], "paper"] + [f"{v:.4f}" for v in PAPER_TABLE1[n]])
        rows.append(["", "ours"] + [_v(res.table1[n][c]) for c in COLUMNS])
    rows.append(["best", "paper"] + [LABELS[res.best[c]["best_paper"]] for c in COLUMNS])
    rows.append(["", "ours"] + [LABELS[res.best[c]["best_ours"]] for c in COLUMNS])
    t1 = Table(
        f"Paper 003, Table 1: scenario '{MAIN_SCENARIO}' (lumped disturbance), seed {SEED}, t >= {res.settings.window_from:g} s",
        ["Controller", "Source"] + [COLUMN_LABELS[c] for c in COLUMNS], rows,
        notes=[f"RMSE_i = sqrt(mean e_i^2), SDTE = population std of T = ||(e_x, e_y, e_z)|| (paper 003's "
               f"definitions) over t >= {res.settings.window_from:g} s (ours: 2 T_c; our reading of the window).",
               "NPBSSM best in ours: " + ", ".join(
                   f"{COLUMN_LABELS[c]} {'yes' if res.best[c]['npbssm_best_ours'] else 'no (rank %d)' % res.best[c]['npbssm_rank_ours']}"
                   for c in COLUMNS)],
    )
    whole = Table(
        "Paper 003, the same runs over the whole episode (t >= 0, including the initial 5.4 m z error)",
        ["Controller"] + [COLUMN_LABELS[c] for c in COLUMNS],
        [[LABELS[n]] + [_v(res.whole_run[n][c]) for c in COLUMNS] for n in CONTROLLERS],
    )
    conv = Table(
        f"Paper 003, convergence under '{NOMINAL_SCENARIO}' (no disturbance), seed {SEED}",
        ["Controller", "Convergence (s)", "Overshoot x (%)", "Overshoot y (%)", "Overshoot z (%)",
         "Peak thrust (N)", "Saturated (%)"],
        [[LABELS[n], seconds(res.convergence[n]["settling_s"])]
         + [f"{res.convergence[n]['overshoot_pct'][a]:.1f}" for a in "xyz"]
         + [f"{res.convergence[n]['peak_thrust_N']:.2f}", f"{res.convergence[n]['saturation_pct']:.2f}"]
         for n in CONTROLLERS],
        notes=[f"Convergence: every position error inside {res.settings.band:g} m to the end of the run; overshoot: "
               "error past zero after the first crossing / the axis's initial error "
               f"({', '.join(f'{v:+.2f}' for v in res.convergence['paper']['initial_error_m'])} m). "
               "Paper: NPBSSM within 2 s without overshoot."],
    )
    ob = res.observer
    do = Table(
        f"Paper 003, NPBSSM disturbance observer on '{MAIN_SCENARIO}': RMS of D_hat - D for t >= {res.settings.window_from:g} s",
        ["Channel", "RMS of D (m/s^2)", "RMS of D_hat - D (m/s^2)"],
        [[f"d{i + 1} ({a})", f"{ob['disturbance_rms'][i]:.3f}", f"{ob['estimation_rms'][i]:.4f}"]
         for i, a in enumerate("xyz")],
        notes=["Paper: \"The disturbance observer accurately estimates disturbances\" (no number given)."],
    )
    return [t1, whole, conv, do, claims_table("Paper 003, Table-1 claims", res.claims["table1"]),
            claims_table("Paper 003, convergence claims", res.claims["convergence"])]


def setup_lines(res: Results) -> list[str]:
    """The setup bullets of the report."""
    s = res.setup
    return [
        f"env {s['env_id']}, seed {s['seed']}, {s['duration_s']:g} s at a {1000 * s['control_period_s']:g} ms "
        "control period",
        f"initial state: position {s['initial_position_m']} m, attitude [0, 0, pi/10] rad (our reading of "
        "the paper's '10 pi'), at rest",
        f"our choices (the paper gives none): rotor limits 0-{s['thrust_max_N']:g} N, L_tau = {s['drag_coefficient_m']:g} m, "
        "the Table-1 window, the rivals' equations and gains, NPBSSM's attitude loop and observer gains",
    ]


def discussion(res: Results) -> str:
    """Where ours differs from the paper, with the numbers of this run."""
    g, b = NPBSSMGains(), BacksteppingGains6()
    e0, e1 = 0.3, res.settings.band
    slow = g.k1 / (g.k2 * (g.alpha - 1.0)) * (e1 ** (1.0 - g.alpha) - e0 ** (1.0 - g.alpha))
    run = res.runs["paper"]
    d_max = float(np.max(np.abs(run["disturbance"][:, :3])))
    paper = dict(zip(COLUMNS, PAPER_TABLE1["paper"]))
    axes = {"x": "rmse_x_m", "y": "rmse_y_m", "z": "rmse_z_m", "psi": "rmse_psi_rad"}
    ratios = {axis: res.table1["paper"][c] / paper[c] for axis, c in axes.items()}
    near = [axis for axis, r in ratios.items() if r <= 2.0]  # of the paper's order: at most twice the paper's
    far = [axis for axis in axes if axis not in near]
    order = (f"on {', '.join(near)} (ours / paper: {', '.join(f'{ratios[a]:.2f}' for a in near)})" if near
             else "on no axis")
    if far:
        order += (f"; its {', '.join(far)} error ({', '.join(f'{ratios[a]:.2f}' for a in far)} of the paper's) "
                  "is dominated by the wound-up integral of the climb")
    wins = sum(not res.best[c]["npbssm_best_ours"] for c in COLUMNS)
    z0 = abs(res.convergence["paper"]["initial_error_m"][2])
    return f"""
### Where ours differs from the paper, and why we think so

- **NPBSSM is not the best on {wins} of the {len(COLUMNS)} columns.** The reason is in NPBSSM's own sliding surface as
  the paper prints it: s = k1 e + k2 int sig^alpha(e) with 1 < alpha < 2. Once s is near zero the error obeys
  k1 e_dot = -k2 sig^alpha(e), which is *slower* than exponential near e = 0 (from {e0:g} m to {e1:g} m it takes
  k1 / (k2 (alpha - 1)) (e1^(1-alpha) - e0^(1-alpha)) = {slow:.1f} s with the paper's k1 = {g.k1:g}, k2 = {g.k2:g},
  alpha = {g.alpha:g}), and the integral that the large initial z error winds up has to be paid back at that
  rate. The predefined-time bound holds for s, not for e. The rivals' linear backstepping parts
  (c1 = {b.c1:g}, c2 = {b.c2:g} 1/s) pull small errors in exponentially.
- **The paper's simulation has no thrust limits; ours does (0-{res.settings.thrust_max:g} N per rotor).** From the
  paper's initial z error of {z0:.1f} m NPBSSM's commanded thrust reaches {res.convergence['paper']['peak_thrust_N']:.1f} N
  per rotor on `paper-nominal`; under the limits every controller climbs at its envelope. We
  added, for all five alike, an acceleration envelope, anti-windup and attitude-priority mixing
  (`baselines/quadrotor_trajectory/dual_loop.py`); the sensitivity table reruns the claims with twice the limit on
  `paper-nominal`.
- **The paper's rivals are not specified**, so their numbers cannot be matched; ours are standard forms
  with one hand-set pass each (docstring of `baselines/quadrotor_trajectory/__init__.py`). The paper's ranking
  (ABS and EVBSSM far behind) does not appear: with the same c1, c2 the rivals differ only in their robust
  terms, which matter little against the lumped disturbance (at most {d_max:.2f} m/s^2 here).
- **NPBSSM's own numbers are of the paper's order** (at most twice the paper's) {order}.
- **Window.** Table 1 over a whole run would include the {z0:.1f} m initial z error (NPBSSM's RMSE_z over the
  whole run: {res.whole_run['paper']['rmse_z_m']:.3f} m, second table, against the paper's {paper['rmse_z_m']:g} m),
  so the paper's numbers must come from a window after convergence; we use t >= {res.settings.window_from:g} s
  (2 T_c).
- **Rounding sensitivity.** The 6-DOF plant runs as a compiled kernel by default; `UAVGYM_NUMBA=0` runs the
  numpy code the kernel is tested against (equal to 1e-12 per step). Saturated rotor thrusts and the
  sign-type terms of the sliding-mode laws amplify rounding differences of that size over the 20 s closed
  loop, so the two paths can differ in the third significant digit of some rows.
"""


def json_report(res: Results) -> dict[str, Any]:
    return jsonable({
        "paper": PAPER, "title": TITLE,
        "conventions": "SI units as in key names; never converged = \"inf\"; absent = null",
        "setup": res.setup,
        "table1": {"scenario": MAIN_SCENARIO, "window_from_s": res.settings.window_from,
                   "paper_values": {n: dict(zip(COLUMNS, v)) for n, v in PAPER_TABLE1.items()},
                   "ours": res.table1, "ours_whole_run": res.whole_run, "best": res.best,
                   "claims": res.claims["table1"]},
        "convergence": {"scenario": NOMINAL_SCENARIO, "paper": PAPER_CLAIMS["convergence"], "ours": res.convergence,
                        "claims": res.claims["convergence"]},
        "observer": res.observer,
    })


# ----------------------------------------------------------------------------------------------------------
# plots


def plot(res: Results, plot_dir: str | os.PathLike[str]) -> list[str]:
    """``paper_positions.png`` (x, y, z and the reference), ``paper_tracking_error.png`` (||e_pos||, log),
    ``nominal_convergence.png`` (position errors, first 8 s, no disturbance), ``paper_disturbance.png``
    (d1..d3 and NPBSSM's estimate). Metres, seconds."""
    figures = FigureWriter(plot_dir, dpi=110)
    plt, save = figures.plt, figures.save
    colors = {"paper": "tab:blue", "itbssm": "tab:orange", "abs": "tab:green", "evbssm": "tab:red",
              "clbs": "tab:purple"}

    fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    ref = res.runs["paper"]
    for i, a in enumerate("xyz"):
        ax[i].plot(ref["time"], ref["reference"][:, i], "k--", lw=1.2, label="reference")
        for n in CONTROLLERS:
            ax[i].plot(res.runs[n]["time"], res.runs[n]["position"][:, i], color=colors[n], lw=0.9, label=LABELS[n])
        ax[i].set_ylabel(f"{a} (m)")
        ax[i].grid(alpha=0.3)
    ax[0].legend(loc="upper right", fontsize=8, ncol=3)
    ax[0].set_title(f"Paper 003, scenario '{MAIN_SCENARIO}': position vs reference")
    ax[-1].set_xlabel("time (s)")
    save(fig, "paper_positions.png")

    fig, ax = plt.subplots(figsize=(9, 4))
    for n in CONTROLLERS:
        r = res.runs[n]
        ax.plot(r["time"], np.linalg.norm(r["tracking_error"][:, :3], axis=1), color=colors[n], lw=0.9, label=LABELS[n])
    ax.axvline(res.settings.window_from, color="k", ls=":", lw=1.0, label="Table-1 window start")
    ax.set_yscale("log")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("||position error|| (m)")
    ax.set_title(f"scenario '{MAIN_SCENARIO}'")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, "paper_tracking_error.png")

    fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for i, a in enumerate("xyz"):
        for n in CONTROLLERS:
            r = res.nominal_runs[n]
            keep = r["time"] <= 8.0
            ax[i].plot(r["time"][keep], r["tracking_error"][keep, i], color=colors[n], lw=0.9, label=LABELS[n])
        ax[i].axhspan(-res.settings.band, res.settings.band, color="0.85", zorder=0)
        ax[i].set_ylabel(f"e_{a} (m)")
        ax[i].grid(alpha=0.3)
    ax[0].legend(loc="upper right", fontsize=8, ncol=3)
    ax[0].set_title(f"scenario '{NOMINAL_SCENARIO}': position errors, first 8 s")
    ax[-1].set_xlabel("time (s)")
    save(fig, "nominal_convergence.png")

    fig, ax = plt.subplots(3, 1, figsize=(9, 6), sharex=True)
    r = res.runs["paper"]
    for i in range(3):
        ax[i].plot(r["time"], r["disturbance"][:, i], "k-", lw=1.4, label="true D")
        ax[i].plot(r["estimate_time"], r["estimate"][:, i], "--", color=colors["paper"], lw=1.0, label="NPBSSM D_hat")
        ax[i].set_ylabel(f"d{i + 1} (m/s^2)")
        ax[i].grid(alpha=0.3)
    ax[0].legend(loc="upper right", fontsize=8)
    ax[-1].set_xlabel("time (s)")
    save(fig, "paper_disturbance.png")
    return figures.written


def terminated(res: Results) -> list[str]:
    """``"scenario/controller: reason"`` for every run that ended early."""
    return [f"{sc}/{n}: {r['termination']}"
            for sc, rs in ((MAIN_SCENARIO, res.runs), (NOMINAL_SCENARIO, res.nominal_runs))
            for n, r in rs.items() if r["termination"]]
