"""The learning table: residual RL against the model-based controllers on every plant, held out.

    python benchmarks/learning.py --json learning.json --markdown learning.md        # all five plants
    python benchmarks/learning.py --envs uavgym/SlungLoad-v0 --seeds 0 --jobs 1       # one plant, one seed

For each plant: trains the residual on the paper's expert (``train.py``'s defaults for that env: the
algorithm, budget and hyperparameters of ``agents/hyperparams/<algo>.yml``, trained on ``randomized``) with
each training seed, pure RL with the same budget, and, where another registered controller beats the
paper's expert on the headline metric, a residual on that controller too. Every policy and controller is
then evaluated on the held-out evaluation seeds of ``randomized`` (1000-1009 by default; training copies
use seeds ``seed .. seed + n_envs - 1``, monitoring 900-902) and on every held-out perturbation of
:mod:`uavgym.perturbations`, paired by evaluation seed against the controller it corrects. Figures are
means over the training seeds with their spread (min to max of the per-seed means). Trainings run in
``--jobs`` processes, each with one torch thread.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uavgym.manifest import PLANTS as _MANIFEST  # noqa: E402

PLANTS = tuple(plant.env_id for plant in _MANIFEST)
"""Every plant's plain id, in the manifest's (paper) order."""
SCENARIO = "randomized"


def _evaluate(env_id: str, controllers: dict[str, Any], seeds: range, perturbation: str | None) -> dict[str, dict[str, list[float]]]:
    from uavgym.evaluation import evaluate

    result = evaluate(env_id, controllers, scenario=SCENARIO, seeds=seeds, perturbation=perturbation)
    return {c: {m: [float(x) for x in v] for m, v in result.values[c].items()} for c in result.controllers}


def baselines_task(env_id: str, seeds: range) -> dict[str, Any]:
    """Every model-based controller of ``env_id`` on the evaluation seeds, plain and perturbed."""
    from baselines import EXPERTS
    from uavgym.control import resolve
    from uavgym.perturbations import PERTURBATIONS

    controllers = {name: resolve(target) for name, target in EXPERTS[env_id].items()}
    out = {"plain": _evaluate(env_id, controllers, seeds, None)}
    for name in PERTURBATIONS:
        out[name] = _evaluate(env_id, {"paper": controllers["paper"]}, seeds, name)
    return out


def training_task(env_id: str, residual: bool, expert: str, seed: int, out: str, seeds: range, perturb: bool,
                  timesteps: int | None) -> dict[str, Any]:
    """Train one run (``train.py``'s defaults for ``env_id``), then evaluate it; its per-seed metrics."""
    import torch

    torch.set_num_threads(1)
    from agents.config import RunConfig
    from agents.controller import controller_factory
    from agents.training import train
    from baselines import EXPERTS
    from uavgym.control import resolve
    from uavgym.perturbations import PERTURBATIONS

    config = RunConfig(env_id=env_id, residual=residual, expert=expert, seed=seed, eval_seed_start=seeds.start,
                       eval_seeds=len(seeds), timesteps=timesteps)
    run_dir = Path(out) / env_id.split("/")[1] / f"{'residual-' + expert if residual else 'pure'}-s{seed}"
    start = time.time()
    train(config, run_dir, progress_bar=False)
    trained = time.time() - start
    policy = controller_factory(run_dir)
    ref = {expert: resolve(EXPERTS[env_id][expert])}
    result = {"plain": _evaluate(env_id, {"policy": policy}, seeds, None)}
    evaluated = time.time() - start - trained
    if perturb:
        for name in PERTURBATIONS:
            result[name] = _evaluate(env_id, {"policy": policy, **ref}, seeds, name)
    return dict(env_id=env_id, residual=residual, expert=expert, seed=seed, run_dir=str(run_dir), config=config.label,
                algo=config.algo, timesteps=config.timesteps, n_envs=config.n_envs, beta=config.beta,
                train_s=trained, eval_s=evaluated, metrics=result)


def best_rival(plain: dict[str, dict[str, list[float]]], headline: str) -> str | None:
    """The registered controller that beats the paper's expert on the headline metric by more than the tie
    tolerance (1 %), or None."""
    best = min(plain, key=lambda c: _mean(plain[c][headline]))
    return best if _mean(plain[best][headline]) < 0.99 * _mean(plain["paper"][headline]) else None


def _mean(values: list[float]) -> float:
    return sum(values) / len(values)


def summarise(env_id: str, base: dict[str, Any], runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Per plant: the headline metric of each controller and run group, changes against the corrected
    controller, divergences, saturation, perturbations."""
    import gymnasium as gym

    import uavgym  # noqa: F401

    headline = gym.make(env_id).unwrapped.headline_metric
    plain = base["plain"]
    controllers = {c: _mean(v[headline]) for c, v in plain.items()}
    out: dict[str, Any] = {"env_id": env_id, "headline": headline, "controllers": controllers, "groups": {}}
    groups: dict[str, list[dict[str, Any]]] = {}
    for run in runs:
        groups.setdefault("pure" if not run["residual"] else f"residual on {run['expert']}", []).append(run)
    for label, members in groups.items():
        ref_name = "paper" if label == "pure" else members[0]["expert"]
        ref = _mean(plain[ref_name][headline])
        per_seed = [_mean(r["metrics"]["plain"]["policy"][headline]) for r in members]
        changes = [100.0 * (v / ref - 1.0) for v in per_seed]
        sat = [_mean(r["metrics"]["plain"]["policy"]["saturation_pct"]) - _mean(plain[ref_name]["saturation_pct"])
               for r in members]
        group = dict(
            reference=ref_name, reference_value=ref, seeds=[r["seed"] for r in members], values=per_seed,
            mean=_mean(per_seed), change_pct=_mean(changes), change_min=min(changes), change_max=max(changes),
            diverged=int(sum(sum(r["metrics"]["plain"]["policy"]["diverged"]) for r in members)),
            episodes=sum(len(r["metrics"]["plain"]["policy"]["diverged"]) for r in members),
            saturation_pp=_mean(sat), train_s=_mean([r["train_s"] for r in members]),
            eval_s=_mean([r["eval_s"] for r in members]), algo=members[0]["algo"], timesteps=members[0]["timesteps"],
            n_envs=members[0]["n_envs"], beta=members[0]["beta"], perturbations={},
        )
        for name in members[0]["metrics"]:
            if name == "plain":
                continue
            pc = []
            for r in members:
                m = r["metrics"][name]
                pc.append(100.0 * (_mean(m["policy"][headline]) / _mean(m[ref_name][headline]) - 1.0))
            group["perturbations"][name] = dict(
                change_pct=_mean(pc), change_min=min(pc), change_max=max(pc),
                diverged=int(sum(sum(r["metrics"][name]["policy"]["diverged"]) for r in members)),
                reference_diverged=int(sum(sum(r["metrics"][name][ref_name]["diverged"]) for r in members)),
            )
        out["groups"][label] = group
    return out


def to_markdown(tables: list[dict[str, Any]], seeds: range) -> str:
    lines = [
        f"Held-out evaluation seeds {seeds.start}-{seeds.stop - 1} of `randomized`; figures are means over the "
        "training seeds, the change against the controller the residual corrects (pure RL: against the paper's "
        "expert) with its range over training seeds in brackets.",
        "",
        "| env (headline metric) | controller | value | change | diverged | saturated time (pp) | train + eval (s) |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for t in tables:
        name = f"`{t['env_id'].split('/')[1]}` ({t['headline']})"
        best = best_rival({c: {t["headline"]: [v]} for c, v in t["controllers"].items()}, t["headline"])
        lines.append(f"| {name} | paper's expert | {t['controllers']['paper']:.4g} | | | | |")
        if best:
            lines.append(f"| | best rival (`{best}`) | {t['controllers'][best]:.4g} | | | | |")
        for label, g in t["groups"].items():
            who = f"{'pure ' + g['algo'] if label == 'pure' else 'residual ' + g['algo'] + ' on `' + g['reference'] + '`'}"
            who += f" ({len(g['seeds'])} seeds, {g['timesteps'] // 1000} k steps)"
            lines.append(
                f"| | {who} | {g['mean']:.4g} | {g['change_pct']:+.0f} % [{g['change_min']:+.0f}, {g['change_max']:+.0f}] "
                f"| {g['diverged']}/{g['episodes']} | {g['saturation_pp']:+.2f} | {g['train_s']:.0f} + {g['eval_s']:.0f} |"
            )
    names = sorted({p for t in tables for g in t["groups"].values() for p in g["perturbations"]})
    lines += ["", "Held-out perturbations (residual on the paper's expert; change of the headline metric against the "
              "expert under the same perturbation, mean [range] over training seeds; diverged episodes):", "",
              "| env | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for t in tables:
        g = t["groups"].get("residual on paper")
        if g is None or not g["perturbations"]:
            continue
        cells = [f"{g['perturbations'][p]['change_pct']:+.0f} % [{g['perturbations'][p]['change_min']:+.0f}, "
                 f"{g['perturbations'][p]['change_max']:+.0f}], div {g['perturbations'][p]['diverged']} "
                 f"(expert {g['perturbations'][p]['reference_diverged']})" for p in names]
        lines.append(f"| `{t['env_id'].split('/')[1]}` | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--envs", nargs="+", default=list(PLANTS), help="plain env ids (default: all five plants)")
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2], help="training seeds of the residual (default: 0 1 2)")
    p.add_argument("--pure-seeds", nargs="*", type=int, default=[0], help="training seeds of pure RL (default: 0)")
    p.add_argument("--eval-seeds", type=int, default=10)
    p.add_argument("--eval-seed-start", type=int, default=1000)
    p.add_argument("--timesteps", type=int, default=None, help="agent steps of every run (default: the file's budget)")
    p.add_argument("--jobs", type=int, default=2, help="parallel processes (default: 2)")
    p.add_argument("--out", default="runs/learning", help="parent directory of the runs (default: %(default)s)")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON")
    p.add_argument("--markdown", metavar="FILE", help="write the table as Markdown")
    args = p.parse_args(argv)
    import gymnasium as gym

    import uavgym  # noqa: F401

    unknown = [e for e in args.envs if e not in PLANTS]
    if unknown:
        print(f"learning.py: error: unknown env {unknown[0]!r}; choose from {', '.join(PLANTS)}", file=sys.stderr)
        return 2
    if Path(args.out).exists() and any(Path(args.out).iterdir()):
        print(f"learning.py: error: {args.out} is not empty; choose another --out", file=sys.stderr)
        return 2
    seeds = range(args.eval_seed_start, args.eval_seed_start + args.eval_seeds)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    start = time.time()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        base = {e: pool.submit(baselines_task, e, seeds) for e in args.envs}
        bases = {e: f.result() for e, f in base.items()}
        jobs = []
        for env_id in args.envs:
            headline = gym.make(env_id).unwrapped.headline_metric
            plain = bases[env_id]["plain"]
            experts = ["paper"] + ([best_rival(plain, headline)] if best_rival(plain, headline) else [])
            for expert in experts:
                for s in args.seeds:
                    jobs.append(pool.submit(training_task, env_id, True, expert, s, args.out, seeds, expert == "paper",
                                            args.timesteps))
            for s in args.pure_seeds:
                jobs.append(pool.submit(training_task, env_id, False, "paper", s, args.out, seeds, False, args.timesteps))
        runs = []
        for job in jobs:
            run = job.result()
            runs.append(run)
            print(f"{run['env_id']} {run['config']} seed {run['seed']}: trained {run['train_s']:.0f} s, "
                  f"evaluated {run['eval_s']:.0f} s ({time.time() - start:.0f} s)", flush=True)
    tables = [summarise(e, bases[e], [r for r in runs if r["env_id"] == e]) for e in args.envs]
    text = to_markdown(tables, seeds)
    print(text)
    if args.json:
        Path(args.json).write_text(json.dumps({"tables": tables, "runs": runs}, indent=1) + "\n")
    if args.markdown:
        Path(args.markdown).write_text(text)
    print(f"done in {time.time() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
