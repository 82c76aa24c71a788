"""``uavgym evaluate``: its options, every argument checked before anything runs, and one table per
perturbation (or one for the scenario itself) from :func:`uavgym.evaluation.evaluate`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym

from baselines import controller_names
from harness.controllers import resolve_controllers
from uavgym.control import ControllerFactory
from uavgym.evaluation import ProgressLine, evaluate, plot, scenario_of
from uavgym.extras import MissingExtra, require
from uavgym.perturbations import PERTURBATIONS, check_perturbation


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``uavgym evaluate``'s options.

    :param parser: the subcommand's parser
    """
    ids = sorted(k for k in gym.registry if k.startswith("uavgym/") and "-Residual-" not in k)
    parser.add_argument("--env", default="uavgym/QuadrotorAttitude-v0", metavar="ID",
                        help=f"plain env id, one of {', '.join(ids)} (default: %(default)s)")
    parser.add_argument("--scenario", default=None,
                        help="scenario name (`uavgym list` shows each env's), or a custom scenario object as "
                             "module:attribute or file.py:attribute (default: the env's default scenario)")
    parser.add_argument(
        "--perturb", nargs="+", default=None, metavar="NAME",
        help=f"held-out perturbations on top of the scenario, one table each ({', '.join(PERTURBATIONS)})",
    )
    parser.add_argument(
        "--controllers", nargs="+", default=None, metavar="CONTROLLER",
        help="expert names (`uavgym list`), training run directories and/or custom controllers as module:Class "
             "or file.py:Class, built as Class(spec, num_envs) (default: every model-based controller of the env)",
    )
    parser.add_argument("--reference", default=None,
                        help="controller to compare against, as given to --controllers or as its label (default: the first)")
    parser.add_argument("--seeds", type=int, default=5, help="number of seeds (default: %(default)s)")
    parser.add_argument("--seed-start", type=int, default=1000, help="first seed, >= 0 (default: %(default)s)")
    parser.add_argument(
        "--jobs", type=int, default=1, metavar="N",
        help="worker processes the controllers are split over, each running its controllers on every seed as one "
             "batch (the numbers are those of 1). Faster only with idle CPU cores and a large batch (the 6-DOF env, "
             "4 controllers x 50 seeds: about 1.4x with 2 jobs on 2 cores); slower for small runs (4 x 10 on the "
             "attitude env) and on busy cores, since every process repeats the per-step overhead "
             "(default: %(default)s)",
    )
    parser.add_argument("--out", metavar="DIR",
                        help="write evaluation.md/.csv/.json into DIR (into DIR/<perturbation>/ with --perturb)")
    parser.add_argument("--plot", metavar="DIR",
                        help="write comparison plots into DIR (DIR/<perturbation>/ each); needs uavgym[plots]")
    parser.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")


def _plan(args: argparse.Namespace) -> tuple[dict[str, ControllerFactory], list[str | None], str | None]:
    """The controllers (by label), the perturbations and the reference's label of a command line, every
    argument checked before anything runs (a ValueError, KeyError or :class:`uavgym.extras.MissingExtra`
    names the first bad one)."""
    if args.env not in gym.registry:
        raise ValueError(f"unknown env id {args.env!r}")
    if "-Residual-" in args.env:
        raise ValueError(f"give the plain env id (the controllers act on the plain env), got {args.env!r}")
    if args.seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {args.seeds}")
    if args.seed_start < 0:
        raise ValueError(f"--seed-start must be >= 0, got {args.seed_start}")
    if args.jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {args.jobs}")
    scenario_of(args.env, args.scenario)
    perturbations: list[str | None] = [check_perturbation(name) for name in args.perturb or []] or [None]
    if args.plot:
        require("plots", ("matplotlib",), "--plot")
    names = args.controllers or controller_names(args.env)
    controllers = resolve_controllers(args.env, names)
    reference = args.reference
    if reference is not None:
        if reference in names:
            reference = list(controllers)[names.index(reference)]
        elif reference not in controllers:
            raise ValueError(f"--reference {args.reference!r} is not among the controllers {list(controllers)}")
    return controllers, perturbations, reference


def main(args: argparse.Namespace) -> int:
    """``uavgym evaluate``: one table per perturbation (or one for the scenario itself), with a progress line
    on stderr; bad arguments give a one-line error and exit status 2."""
    try:
        controllers, perturbations, reference = _plan(args)
    except (ValueError, KeyError, FileNotFoundError, MissingExtra) as err:
        message = err.args[0] if isinstance(err, KeyError) and err.args else str(err)
        print(f"uavgym evaluate: error: {message}", file=sys.stderr)
        return 2
    seeds = range(args.seed_start, args.seed_start + args.seeds)
    for perturbation in perturbations:
        label = f"evaluate {len(controllers)} controller(s) x {len(seeds)} seed(s)" + (f", {perturbation}" if perturbation else "")
        result = evaluate(
            args.env,
            controllers,
            scenario=args.scenario,
            seeds=seeds,
            reference=reference,
            keep_trajectories=bool(args.plot),
            perturbation=perturbation,
            progress=None if args.no_progress else ProgressLine(label),
            jobs=args.jobs,
        )
        print(result.to_markdown())
        sub = perturbation if args.perturb else ""
        if args.out:
            for path in result.write(Path(args.out) / sub):
                print(f"wrote {path}")
        if args.plot:
            for path in plot(result, Path(args.plot) / sub):
                print(f"wrote {path}")
    return 0
