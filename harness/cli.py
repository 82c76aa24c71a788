"""The ``uavgym`` command line: ``uavgym list``, ``uavgym evaluate ...``, ``uavgym train ...``, ``uavgym sweep ...``,
``uavgym reproduce 000``, ``uavgym --version``.

The console script ``uavgym`` and ``python -m harness`` run :func:`main`. It imports ``baselines`` (and
``agents`` for training and trained models) lazily, inside the subcommands, so ``uavgym --version`` and
``uavgym list`` load neither torch nor SB3. A subcommand that needs a missing extra (``uavgym[rl]``,
``uavgym[plots]``) says so in one line and exits with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Sequence

from uavgym import __version__
from uavgym.extras import MissingExtra


def _reproduce(args: argparse.Namespace) -> int:
    if args.jobs is not None and args.jobs < 1:
        print(f"uavgym reproduce: error: --jobs must be >= 1, got {args.jobs}", file=sys.stderr)
        return 2
    if args.plot is not None:
        from uavgym.extras import require

        require("plots", ("matplotlib",), "--plot")
    from baselines.reproduction import run_reproduction

    return run_reproduction(args.paper, json_path=args.json, plot_dir=args.plot, markdown_path=args.markdown,
                            jobs=args.jobs)


def _list(args: argparse.Namespace) -> int:
    print(catalogue())
    return 0


def catalogue() -> str:
    """What ``uavgym list`` prints: every plain env id with its scenarios (the default first), its
    controllers and its residual id, then the held-out perturbations."""
    import gymnasium as gym

    import uavgym  # noqa: F401  (registers the ids)
    from baselines import controller_names
    from uavgym.perturbations import PERTURBATIONS
    from uavgym.scenarios import scenario_table

    lines = []
    for env_id in sorted(k for k in gym.registry if k.startswith("uavgym/") and "-Residual-" not in k):
        table, default = scenario_table(env_id)
        others = [name for name in table if name != default]
        residual = [k for k, spec in gym.registry.items() if spec.kwargs.get("env_id") == env_id]
        lines += [
            env_id,
            f"  scenarios:   {default} (default), {', '.join(others)}",
            f"  controllers: {', '.join(controller_names(env_id))} (paper: the expert)",
        ] + [f"  residual id: {r} (expert inside; the action corrects its input)" for r in residual]
    lines.append(f"perturbations (evaluate --perturb): {', '.join(PERTURBATIONS)}")
    return "\n".join(lines)


def _agents_command(name: str, argv: Sequence[str]) -> int:
    """``uavgym train`` / ``uavgym sweep``: the ``main`` of :mod:`agents.cli` / :mod:`agents.sweep`, or one line
    naming the missing extra."""
    try:
        module = importlib.import_module({"train": "agents.cli", "sweep": "agents.sweep"}[name])
    except MissingExtra as err:
        print(f"uavgym {name}: error: {err}", file=sys.stderr)
        return 2
    return module.main(argv, prog=f"uavgym {name}")


def build_parser() -> argparse.ArgumentParser:
    """The ``uavgym`` parser (``train`` and ``sweep`` take the arguments of :mod:`agents.cli` and
    :mod:`agents.sweep` and are dispatched by :func:`main` before this parser runs)."""
    parser = argparse.ArgumentParser(
        prog="uavgym", description="Gymnasium UAV envs: list them, evaluate controllers, train residual RL, "
                                   "reproduce the papers' tables.")
    parser.add_argument("--version", action="version", version=f"uavgym {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    ls = sub.add_parser("list", help="the env ids, each id's scenarios and controllers, the perturbations")
    ls.set_defaults(func=_list)

    from harness import evaluate

    ev = sub.add_parser("evaluate", help="run controllers on a scenario over seeds and compare them")
    evaluate.add_arguments(ev)
    ev.set_defaults(func=evaluate.main)

    sub.add_parser("train", help="residual RL on an env, then the comparison table (uavgym train --help; "
                                 "needs uavgym[rl])", add_help=False)
    sub.add_parser("sweep", help="a grid of training runs over settings and seeds as Ray tasks, then one table "
                                 "over the training seeds (uavgym sweep --help; needs uavgym[rl,sweep])", add_help=False)

    rep = sub.add_parser("reproduce", help="run a paper's experiments and print its tables beside ours")
    rep.add_argument("paper", help="paper number, e.g. 000, or all")
    rep.add_argument("--json", metavar="FILE", help="write the numbers as JSON")
    rep.add_argument("--plot", metavar="DIR", help="write PNG plots into DIR (needs uavgym[plots])")
    rep.add_argument("--markdown", metavar="FILE", help="write the tables as a Markdown section")
    rep.add_argument("--jobs", type=int, default=None, metavar="N",
                     help="worker processes (default: the CPUs available; 1 runs everything in this process)")
    rep.set_defaults(func=_reproduce)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``uavgym`` subcommand; its exit status.

    :param argv: the arguments (default: ``sys.argv[1:]``)
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["train"]:
        return _agents_command("train", argv[1:])
    if argv[:1] == ["sweep"]:
        return _agents_command("sweep", argv[1:])
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except MissingExtra as err:
        print(f"uavgym {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
