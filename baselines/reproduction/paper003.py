"""Reproduction of paper 003: NPBSSM quadrotor trajectory tracking (Table 1 and the convergence claim).

Paper: "Non-singular predefined-time backstepping sliding mode trajectory tracking control for quadrotor
UAVs" (seed text ``003_dbded064bdab0c42.txt``; RECOVERED.md section 3). It compares its NPBSSM with ITBSSM,
ABS, EVBSSM and CLBS (:mod:`baselines.quadrotor_6dof`; the paper gives no equations for the four rivals,
ours are standard published forms, cited in their docstrings).

Two experiments on ``uavgym/QuadrotorTrajectory-v0`` with seed :data:`SEED` (both scenarios are
deterministic):

1. **Table 1** (scenario ``paper``, with the lumped disturbance): RMSE_x, RMSE_y, RMSE_z, RMSE_psi and
   SDTE of the five controllers, exactly as the paper defines them (:func:`uavgym.metrics.rmse_per_axis`,
   :func:`uavgym.metrics.sdte`), over the samples with t >= :data:`WINDOW_FROM` (our reading of the
   window: the paper's predefined-time bound 2 T_c = 6 s; the paper's own numbers cannot include its 5.4 m
   initial z error). The whole-run values are printed too.
2. **Convergence** (scenario ``paper-nominal``, the paper's "normal conditions"): convergence time = time
   after which every position error stays inside :data:`uavgym.envs.quadrotor_6dof.CONVERGENCE_BAND`
   (0.05 m, our choice); overshoot per axis = the largest error past zero after the first zero crossing,
   divided by that axis's initial error (:func:`uavgym.metrics.overshoot`), in %. The paper claims NPBSSM
   "converges within 2 s without overshoot, while others exhibit slower convergence or overshoot"; "no
   overshoot" is < :data:`NO_OVERSHOOT_PCT` % (our threshold).

A claim "A is lower than B" passes only if the difference exceeds :data:`TIE_REL` of the larger number.
JSON: SI units in key names, ``"inf"`` for a run that never converged, null for absent values.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import uavgym  # noqa: F401  (registers the env ids)
from baselines import make_controller
from baselines.reproduction.report import (
    FigureWriter, Table, claim, claims_table, jsonable, lower, markdown_section, regenerate_intro, run_paper,
    seconds, text_section,
)
from uavgym import metrics
from uavgym.envs.quadrotor_6dof import CONVERGENCE_BAND
from uavgym.rollout import rollout
from uavgym.scenarios.quadrotor_6dof import get_scenario

PAPER = "003"
TITLE = "Non-singular predefined-time backstepping sliding mode (NPBSSM) trajectory tracking of a quadrotor"
ENV_ID = "uavgym/QuadrotorTrajectory-v0"
SEED = 0
"""Seed of every run (the scenarios used here draw nothing random)."""

CONTROLLERS = ("itbssm", "abs", "evbssm", "clbs", "paper")
"""Names in :data:`baselines.EXPERTS`, in the paper's Table-1 order (``"paper"`` is NPBSSM)."""
LABELS = {"itbssm": "ITBSSM", "abs": "ABS", "evbssm": "EVBSSM", "clbs": "CLBS", "paper": "NPBSSM"}

MAIN_SCENARIO = "paper"
NOMINAL_SCENARIO = "paper-nominal"
WINDOW_FROM = 6.0
"""Start (s) of the Table-1 window: 2 T_c with the paper's T_c = 3 s (our reading)."""
NO_OVERSHOOT_PCT = 5.0
"""Our threshold for the paper's "without overshoot" (%)."""
CLAIMED_CONVERGENCE_S = 2.0
TIE_REL = 0.01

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


# ----------------------------------------------------------------------------------------------------------
# running and measuring


def _simulate(scenario: str, controller: str) -> dict[str, Any]:
    env = gym.make(ENV_ID, scenario=scenario)
    try:
        ctrl = make_controller(ENV_ID, controller, env.unwrapped.control_spec)
        return rollout(env, ctrl, seed=SEED)
    finally:
        env.close()


def table1_metrics(run: dict[str, Any], t_from: float) -> dict[str, float]:
    """RMSE_x, RMSE_y, RMSE_z, RMSE_psi and SDTE (paper 003's definitions) over t >= ``t_from`` (inf for
    a terminated run)."""
    if run["termination"] is not None:
        return {k: float("inf") for k in COLUMNS}
    t, e = np.asarray(run["time"]), np.asarray(run["tracking_error"])
    keep = t >= t_from
    r = metrics.rmse_per_axis(e[keep])
    return {"rmse_x_m": float(r[0]), "rmse_y_m": float(r[1]), "rmse_z_m": float(r[2]),
            "rmse_psi_rad": float(r[3]), "sdte_m": metrics.sdte(e[keep, :3])}


def convergence_metrics(run: dict[str, Any]) -> dict[str, Any]:
    """Convergence time (s) and per-axis overshoot (%) of one run (definitions in the module docstring)."""
    t, e = np.asarray(run["time"]), np.asarray(run["tracking_error"])
    over = {}
    for i, axis in enumerate("xyz"):
        e0 = abs(float(e[0, i]))
        over[axis] = 100.0 * metrics.overshoot(t, e[:, i], e0, band=CONVERGENCE_BAND) if e0 >= CONVERGENCE_BAND else 0.0
    return {
        "termination": run["termination"],
        "convergence_s": metrics.settling_time(t, e[:, :3], band=CONVERGENCE_BAND),
        "overshoot_pct": over,
        "overshoot_max_pct": max(over.values()),
        "initial_error_m": [float(v) for v in e[0, :3]],
        "peak_thrust_N": float(np.max(run["commanded_input"])),
        "saturation_pct": 100.0 * metrics.saturation_occurrence(run["saturated"]).fraction,
    }


@dataclass
class Results:
    setup: dict[str, Any]
    table1: dict[str, dict[str, float]]
    whole_run: dict[str, dict[str, float]]
    convergence: dict[str, dict[str, Any]]
    observer: dict[str, Any]
    best: dict[str, dict[str, Any]]
    claims: dict[str, list[dict[str, Any]]]
    runs: dict[str, dict[str, Any]]
    nominal_runs: dict[str, dict[str, Any]]


def compute() -> Results:
    """Run both experiments (10 episodes) and evaluate the claims."""
    runs = {name: _simulate(MAIN_SCENARIO, name) for name in CONTROLLERS}
    nominal = {name: _simulate(NOMINAL_SCENARIO, name) for name in CONTROLLERS}
    table1 = {n: table1_metrics(r, WINDOW_FROM) for n, r in runs.items()}
    whole = {n: table1_metrics(r, 0.0) for n, r in runs.items()}
    conv = {n: convergence_metrics(r) for n, r in nominal.items()}

    best: dict[str, dict[str, Any]] = {}
    for col in COLUMNS:
        ours = {n: table1[n][col] for n in CONTROLLERS}
        winner = min(ours, key=ours.get)
        others = [ours[n] for n in CONTROLLERS if n != "paper"]
        paper_col = {n: PAPER_TABLE1[n][COLUMNS.index(col)] for n in CONTROLLERS}
        best[col] = {"best_ours": winner, "best_paper": min(paper_col, key=paper_col.get),
                     "npbssm_best_ours": all(lower(ours["paper"], o, TIE_REL) for o in others),
                     "npbssm_rank_ours": 1 + sum(v < ours["paper"] for v in others)}

    # disturbance observer (NPBSSM): RMS of D_hat - D on the translational channels, in the window
    r = runs["paper"]
    te = r["estimate_time"]
    err = metrics.estimation_error_rms(te, r["estimate"][:, :3], r["disturbance"][:-1, :3], WINDOW_FROM)
    d_rms = metrics.rmse_per_axis(r["disturbance"][:-1][te >= WINDOW_FROM, :3])
    observer = {"estimation_rms": [float(v) for v in err], "disturbance_rms": [float(v) for v in d_rms]}

    sc = get_scenario(MAIN_SCENARIO)
    setup = {
        "env_id": ENV_ID, "seed": SEED, "duration_s": sc.duration, "control_period_s": sc.control_period,
        "window_from_s": WINDOW_FROM, "convergence_band_m": CONVERGENCE_BAND,
        "no_overshoot_threshold_pct": NO_OVERSHOOT_PCT, "initial_position_m": list(sc.initial_position),
        "initial_attitude_rad": list(sc.initial_attitude), "tie_relative": TIE_REL,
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
        claim(f"NPBSSM converges within {CLAIMED_CONVERGENCE_S:g} s (band {CONVERGENCE_BAND:g} m)", "within 2 s",
               seconds(cp["convergence_s"]) + " s", cp["convergence_s"] <= CLAIMED_CONVERGENCE_S),
        claim(f"NPBSSM without overshoot (< {NO_OVERSHOOT_PCT:g} %, our threshold)", "no overshoot",
               f"{cp['overshoot_max_pct']:.1f} %", cp["overshoot_max_pct"] < NO_OVERSHOOT_PCT),
        claim("every rival converges slower or overshoots more than NPBSSM", "others slower or overshoot",
               ", ".join(f"{LABELS[n]} {seconds(conv[n]['convergence_s'])} s / {conv[n]['overshoot_max_pct']:.0f} %"
                         for n in CONTROLLERS if n != "paper"),
               all(lower(cp["convergence_s"], o["convergence_s"], TIE_REL) or lower(cp["overshoot_max_pct"], o["overshoot_max_pct"], TIE_REL)
                   for o in others)),
    ]
    return Results(setup, table1, whole, conv, observer, best,
                   {"table1": claims_t1, "convergence": claims_conv}, runs, nominal)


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
        f"Paper 003, Table 1: scenario '{MAIN_SCENARIO}' (lumped disturbance), seed {SEED}, t >= {WINDOW_FROM:g} s",
        ["Controller", "Source"] + [COLUMN_LABELS[c] for c in COLUMNS], rows,
        notes=[f"RMSE_i = sqrt(mean e_i^2), SDTE = population std of T = ||(e_x, e_y, e_z)|| (paper 003's "
               f"definitions) over t >= {WINDOW_FROM:g} s = 2 T_c (our reading of the window).",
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
        [[LABELS[n], seconds(res.convergence[n]["convergence_s"])]
         + [f"{res.convergence[n]['overshoot_pct'][a]:.1f}" for a in "xyz"]
         + [f"{res.convergence[n]['peak_thrust_N']:.2f}", f"{res.convergence[n]['saturation_pct']:.2f}"]
         for n in CONTROLLERS],
        notes=[f"Convergence: every position error inside {CONVERGENCE_BAND:g} m to the end of the run; overshoot: "
               "error past zero after the first crossing / the axis's initial error "
               f"({', '.join(f'{v:+.2f}' for v in res.convergence['paper']['initial_error_m'])} m). "
               "Paper: NPBSSM within 2 s without overshoot."],
    )
    ob = res.observer
    do = Table(
        f"Paper 003, NPBSSM disturbance observer on '{MAIN_SCENARIO}': RMS of D_hat - D for t >= {WINDOW_FROM:g} s",
        ["Channel", "RMS of D (m/s^2)", "RMS of D_hat - D (m/s^2)"],
        [[f"d{i + 1} ({a})", f"{ob['disturbance_rms'][i]:.3f}", f"{ob['estimation_rms'][i]:.4f}"]
         for i, a in enumerate("xyz")],
        notes=["Paper: \"The disturbance observer accurately estimates disturbances\" (no number given)."],
    )
    return [t1, whole, conv, do, claims_table("Paper 003, Table-1 claims", res.claims["table1"]),
            claims_table("Paper 003, convergence claims", res.claims["convergence"])]


def _setup_lines(res: Results) -> list[str]:
    s = res.setup
    return [
        f"env {s['env_id']}, seed {s['seed']}, {s['duration_s']:g} s at a {1000 * s['control_period_s']:g} ms "
        "control period",
        f"initial state: position {s['initial_position_m']} m, attitude [0, 0, pi/10] rad (our reading of "
        "the paper's '10 pi'), at rest",
        "our choices (the paper gives none): rotor limits 0-10 N, L_tau = 0.0245 m, the Table-1 window, the "
        "rivals' equations and gains, NPBSSM's attitude loop and observer gains",
    ]


def text_report(res: Results) -> str:
    """The plain-text report (what goes to stdout)."""
    return text_section(f"Paper 003: {TITLE}", _setup_lines(res), tables(res))


DISCUSSION = """
### Where ours differs from the paper, and why we think so

- **Our rivals beat NPBSSM on most columns.** The reason is in NPBSSM's own sliding surface as the paper
  prints it: s = k1 e + k2 int sig^alpha(e) with 1 < alpha < 2. Once s is near zero the error obeys
  k1 e_dot = -k2 sig^alpha(e), which is *slower* than exponential near e = 0 (from 0.3 m to 0.05 m takes
  ~5 s with k1 = k2 = 1, alpha = 1.5), and the integral that the large initial z error winds up has to be
  paid back at that rate. The predefined-time bound holds for s, not for e. The rivals' linear backstepping
  parts (c1 = 2, c2 = 4 1/s) pull small errors in exponentially.
- **The paper's simulation has no thrust limits; ours does (0-10 N per rotor).** The paper's initial
  z error of 5.4 m with NPBSSM's superlinear terms asks for more than 100 N per rotor in the first second;
  under the limits every controller climbs at its envelope and overshoots, so nobody meets "within 2 s
  without overshoot". We added, for all five alike, an acceleration envelope, anti-windup and
  attitude-priority mixing; without them NPBSSM diverges on `paper-nominal`.
- **The paper's rivals are not specified**, so their numbers cannot be matched; ours are standard forms
  with one hand-set pass each (module docstring of `baselines/quadrotor_6dof.py`). The paper's ranking
  (ABS and EVBSSM far behind) does not appear: with the same c1, c2 the rivals differ only in their robust
  terms, which matter little against a 1 m/s^2 disturbance.
- **NPBSSM's own numbers are close to the paper's** on x, y and psi (within a factor of ~1.5), which
  suggests our reading of the controller and observer is near the paper's; its z error is dominated by
  the wound-up integral of the climb.
- **Window.** Table 1 over a whole run would include the 5.4 m initial z error (RMSE_z ~ 1 m, second
  table), two orders above the paper's 0.0498 m, so the paper's numbers must come from a window after
  convergence; we use t >= 2 T_c = 6 s.
- **Rounding sensitivity.** The 6-DOF plant runs as a compiled kernel by default; with `UAVGYM_NUMBA=0`
  (the numpy code the kernel is tested against, equal to 1e-12 per step) some rows change in the third
  significant digit (NPBSSM's RMSE_z 0.0663 instead of 0.0643 m in our runs). Saturated rotor thrusts
  and the sign-type terms of the sliding-mode laws amplify rounding differences of 1e-16 over the 20 s
  closed loop; the ranking of the controllers is the same on both paths.
"""


def markdown_report(res: Results) -> str:
    """The Markdown section that docs/REPRODUCTION.md includes."""
    return markdown_section(f"Paper 003: {TITLE}", regenerate_intro(PAPER, ours="ours"), _setup_lines(res),
                            tables(res), DISCUSSION)


def json_report(res: Results) -> dict[str, Any]:
    return jsonable({
        "paper": PAPER, "title": TITLE,
        "conventions": "SI units as in key names; never converged = \"inf\"; absent = null",
        "setup": res.setup,
        "table1": {"scenario": MAIN_SCENARIO, "window_from_s": WINDOW_FROM,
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
    ax.axvline(WINDOW_FROM, color="k", ls=":", lw=1.0, label="Table-1 window start")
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
        ax[i].axhspan(-CONVERGENCE_BAND, CONVERGENCE_BAND, color="0.85", zorder=0)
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


# ----------------------------------------------------------------------------------------------------------
# entry point


def run(json_path: str | os.PathLike[str] | None = None, plot_dir: str | os.PathLike[str] | None = None,
        markdown_path: str | os.PathLike[str] | None = None) -> int:
    """Run paper 003's reproduction, print the tables, write the requested files; return 0 (failed claims
    are findings, not errors)."""
    def terminated(res: Results) -> list[str]:
        return [f"{sc}/{n}: {r['termination']}"
                for sc, rs in ((MAIN_SCENARIO, res.runs), (NOMINAL_SCENARIO, res.nominal_runs))
                for n, r in rs.items() if r["termination"]]

    return run_paper(compute, text_report, json_report, markdown_report, plot, json_path=json_path,
                     plot_dir=plot_dir, markdown_path=markdown_path, terminated=terminated)
