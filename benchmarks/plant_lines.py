"""Lines of plant-specific env code (batch + env, vector env, kernel) per plant, now and at a git revision.

    python benchmarks/plant_lines.py                 # against 52c04fd, the last commit before issue 15
    python benchmarks/plant_lines.py --base REV

A plant's env code is ``uavgym/envs/<plant>.py`` (its batch and env), ``uavgym/vector/<plant>.py`` (its
vector env, before the one vector entry point) and ``uavgym/kernels/<plant>.py`` (its compiled period).
"Code lines" leave out blank lines, comments and docstrings; "lines" are the files' lengths. The shared
base (``uavgym/envs/batch.py``, ``uavgym/vector/plant.py``, ``uavgym/kernels/rk4.py``) is counted once, apart.
"""

from __future__ import annotations

import argparse
import io
import subprocess
import sys
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uavgym.manifest import PLANTS  # noqa: E402

BEFORE_ISSUE_15 = "52c04fd"
FORMER_NAMES = {"quadrotor_trajectory": "quadrotor_6dof", "fixed_wing_attitude": "fixed_wing"}
"""The plants' module names before issue 15 gave each plant its id's name, where they differed."""
SHARED = ("uavgym/envs/batch.py", "uavgym/vector/plant.py", "uavgym/kernels/rk4.py")
_SKIP = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENDMARKER}
_STATEMENT_EDGE = {tokenize.NEWLINE, tokenize.NL, tokenize.INDENT, tokenize.DEDENT, tokenize.ENDMARKER}


def code_lines(source: str) -> int:
    """Lines that hold code: not blank, not comments, not docstrings (a string that is a statement alone)."""
    tokens = list(tokenize.generate_tokens(io.StringIO(source).readline))
    lines: set[int] = set()
    for i, token in enumerate(tokens):
        if token.type in _SKIP:
            continue
        if token.type == tokenize.STRING:
            before = tokens[i - 1].type if i else tokenize.NEWLINE
            after = tokens[i + 1].type if i + 1 < len(tokens) else tokenize.NEWLINE
            if before in _STATEMENT_EDGE and after in _STATEMENT_EDGE:
                continue
        lines.update(range(token.start[0], token.end[0] + 1))
    return len(lines)


def read(path: str, rev: str | None) -> str | None:
    """The text of ``path`` in the working tree (rev None) or at ``rev``; None where it does not exist."""
    if rev is None:
        file = ROOT / path
        return file.read_text() if file.is_file() else None
    done = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{path}"], capture_output=True, text=True)
    return done.stdout if done.returncode == 0 else None


def count(paths: list[str], rev: str | None) -> tuple[int, int]:
    """(lines, code lines) of the files among ``paths`` that exist."""
    sources = [s for s in (read(p, rev) for p in paths) if s is not None]
    return sum(len(s.splitlines()) for s in sources), sum(code_lines(s) for s in sources)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default=BEFORE_ISSUE_15, help="git revision to compare with (default %(default)s)")
    args = parser.parse_args(argv)
    known = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--verify", "--quiet", f"{args.base}^{{commit}}"],
                           capture_output=True, text=True)
    if known.returncode != 0:
        print(f"plant_lines.py: error: {args.base!r} is not a commit of this repository", file=sys.stderr)
        return 2
    print(f"| plant | lines {args.base} | lines now | code lines {args.base} | code lines now | change (code) |")
    print("|---|---|---|---|---|---|")
    for spec in PLANTS:
        def paths(name: str) -> list[str]:
            return [f"uavgym/{folder}/{name}.py" for folder in ("envs", "vector", "kernels")]

        former = paths(FORMER_NAMES.get(spec.name, spec.name))  # at a revision before the renames
        (old, old_code) = max(count(former, args.base), count(paths(spec.name), args.base))
        (new, new_code) = count(paths(spec.name), None)
        print(f"| {spec.name} | {old} | {new} | {old_code} | {new_code} | {100 * (new_code / old_code - 1):+.0f} % |")
    lines, code = count(list(SHARED), None)
    print(f"shared base now ({', '.join(SHARED)}): {lines} lines, {code} code lines")
    return 0


if __name__ == "__main__":
    sys.exit(main())
