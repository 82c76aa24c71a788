"""The ``uavgym`` command line: ``uavgym reproduce 000``, ``uavgym evaluate ...``.

This module is the top of the stack: it imports ``baselines`` (and ``agents`` when a trained model is
evaluated) lazily, inside the subcommands. Nothing in ``uavgym`` imports it.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence


def _reproduce(args: argparse.Namespace) -> int:
    from baselines.reproduction import run_reproduction

    return run_reproduction(args.paper, json_path=args.json, plot_dir=args.plot, markdown_path=args.markdown)


def _evaluate(args: argparse.Namespace) -> int:
    from uavgym.evaluation import main as evaluate_main

    return evaluate_main(args)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="uavgym", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    rep = sub.add_parser("reproduce", help="run a paper's experiments and print its tables beside ours")
    rep.add_argument("paper", help="paper number, e.g. 000")
    rep.add_argument("--json", metavar="FILE", help="write the numbers as JSON")
    rep.add_argument("--plot", metavar="DIR", help="write PNG plots into DIR")
    rep.add_argument("--markdown", metavar="FILE", help="write the tables as a Markdown section")
    rep.set_defaults(func=_reproduce)

    from uavgym.evaluation import add_arguments

    ev = sub.add_parser("evaluate", help="run controllers on a scenario over seeds and compare them")
    add_arguments(ev)
    ev.set_defaults(func=_evaluate)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
