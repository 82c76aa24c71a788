"""Reproductions of the seed papers' experiments: ``uavgym reproduce NNN``.

Each paper has one module here (``paper000.py``, ...) with a ``run(json_path, plot_dir, markdown_path) -> int``
that runs the paper's experiments with our envs and controllers, prints the paper's tables with our numbers
beside them, and optionally writes JSON, Markdown and PNG plots. :data:`PAPERS` is the dispatch table: to add
a paper, add its module and one line there.
"""

from __future__ import annotations

import importlib
import sys
from os import PathLike
from typing import Union

PathArg = Union[str, "PathLike[str]", None]

PAPERS: dict[str, tuple[str, str]] = {
    "000": (
        "baselines.reproduction.paper000",
        "quadrotor attitude: finite-time command-filtered backstepping with virtual-control-law saturation",
    ),
}
"""Paper number (three digits) -> (module with a ``run`` function, one-line title)."""


def normalize_paper(paper: str) -> str | None:
    """``"0"``, ``"00"``, ``"000"`` -> ``"000"``; None for anything that is not a non-negative number."""
    text = str(paper).strip()
    if not text.isdigit():
        return None
    return f"{int(text):03d}"


def available() -> str:
    """The known papers, one ``NNN  title`` per line, for error messages and help."""
    return "\n".join(f"  {key}  {title}" for key, (_, title) in sorted(PAPERS.items()))


def run_reproduction(paper: str, json_path: PathArg = None, plot_dir: PathArg = None,
                     markdown_path: PathArg = None) -> int:
    """Run the reproduction of ``paper`` and return the process exit code.

    :param paper: paper number, e.g. ``"000"`` (leading zeros optional: ``"0"`` is paper 000)
    :param json_path: write every number as JSON to this file
    :param plot_dir: write PNG plots into this folder (created if missing)
    :param markdown_path: write the tables as a Markdown section to this file
    :return: 0 when the experiments ran; 2 for an unknown paper number (message on stderr)
    """
    key = normalize_paper(paper)
    if key is None or key not in PAPERS:
        print(f"uavgym reproduce: unknown paper {paper!r}; available papers:\n{available()}", file=sys.stderr)
        return 2
    module = importlib.import_module(PAPERS[key][0])
    return int(module.run(json_path=json_path, plot_dir=plot_dir, markdown_path=markdown_path))
