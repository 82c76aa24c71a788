"""Wall time of a sweep of training seeds against one training run (issue 14's target: <= 1.7x for 3 seeds).

    python benchmarks/sweep_scaling.py                      # train.py's default run, then a 3-seed sweep of it
    python benchmarks/sweep_scaling.py --seeds 4 --json F   # another sweep size; the figures as JSON
    python benchmarks/sweep_scaling.py -- --timesteps 100000  # arguments after -- go to both commands

Runs, one after the other on an otherwise idle machine, ``python train.py --seed 0`` (the quick start's main
job) and ``uavgym sweep --seeds 0 1 ... --no-progress`` (the same configuration, one trial per seed, on a
local Ray with all of this machine's cores), each timed from the command's start to its exit: Ray's start,
the trials' process start-up, training, each trial's comparison table and the sweep's report are all in
the sweep's time, as they are in what a user waits for. It prints both times, their ratio and the sweep's
table (the mean and 95 % interval over the training seeds), and then the floor the cores set: the same
``train.py`` runs started at once as plain processes, without Ray.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_RATIO = 1.7
"""Issue 14: a sweep of 3 training seeds of the default run in at most 1.7x the wall time of one run."""


def timed(commands: list[list[str]], logs: list[Path]) -> float:
    """Start ``commands`` together from the repository root, each with its output in its log; the wall time in
    seconds until the last has exited.

    :raises SystemExit: a command failed (its log's tail is printed)
    """
    start = time.perf_counter()
    handles = [log.open("w") for log in logs]
    try:
        procs = [subprocess.Popen(c, cwd=ROOT, stdout=fh, stderr=subprocess.STDOUT) for c, fh in zip(commands, handles)]
        codes = [proc.wait() for proc in procs]
    finally:
        for fh in handles:
            fh.close()
    seconds = time.perf_counter() - start
    for command, log, code in zip(commands, logs, codes):
        if code != 0:
            sys.exit(f"{' '.join(command[:3])} ... failed with exit status {code}:\n"
                     + "\n".join(log.read_text().splitlines()[-15:]))
    return seconds


def uavgym_command() -> str:
    """The ``uavgym`` console script of this Python (the one ``pip install`` put beside it)."""
    beside = Path(sys.executable).with_name("uavgym")
    found = str(beside) if beside.is_file() else shutil.which("uavgym")
    if not found:
        sys.exit("the uavgym command is not installed: pip install -e '.[dev]'")
    return found


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=3, help="training seeds of the sweep (default: 3)")
    p.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    p.add_argument("--keep", metavar="DIR", help="keep the run directories in DIR (default: a temporary directory)")
    args = p.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    if args.seeds < 1:
        p.error("--seeds must be >= 1")
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="uavgym-sweep-scaling-"))
    work.mkdir(parents=True, exist_ok=True)
    def train(seed: int, out: str) -> list[str]:
        return [sys.executable, "train.py", "--seed", str(seed), "--no-progress", "--out", str(work / out), *extra]

    one = timed([train(0, "single")], [work / "single.log"])
    print(f"one run (python train.py --seed 0): {one:.1f} s")
    seeds = [str(s) for s in range(args.seeds)]
    sweep = timed([[uavgym_command(), "sweep", "--seeds", *seeds, "--no-progress", "--out", str(work / "sweep"), *extra]],
                  [work / "sweep.log"])
    ratio = sweep / one
    print(f"sweep of {args.seeds} seeds (uavgym sweep --seeds {' '.join(seeds)}): {sweep:.1f} s on {os.cpu_count()} cores")
    print(f"ratio: {ratio:.2f}x one run" + (f" (target <= {TARGET_RATIO}x for 3 seeds)" if args.seeds == 3 else ""))
    floor = timed([train(s, "floor") for s in range(args.seeds)], [work / f"floor-{s}.log" for s in range(args.seeds)])
    print(f"the same {args.seeds} train.py runs started at once, without Ray (the cores' floor): {floor:.1f} s, "
          f"{floor / one:.2f}x one run")
    print((work / "sweep" / "sweep.md").read_text())
    if args.json:
        figures = {"cores": os.cpu_count(), "seeds": args.seeds, "extra": extra, "one_run_s": one, "sweep_s": sweep,
                   "ratio": ratio, "without_ray_s": floor, "without_ray_ratio": floor / one}
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    if not args.keep:
        shutil.rmtree(work)
    return 0


if __name__ == "__main__":
    sys.exit(main())
