"""What every paper reproduction (``paperNNN.py``) shares: tables, claims, JSON, the report and the plots.

- :class:`Table`: a titled table of strings, rendered as fixed-width text (stdout) or Markdown.
- Claims: :func:`claim` builds one ``{"claim", "paper", "ours", "pass"}`` record, :func:`claims_table`
  renders a list of them, :func:`verdict` spells one verdict; :func:`tie` and :func:`lower` are the
  "A is lower than B, by more than a tie" comparison the claims use.
- :func:`jsonable`: plain JSON values (numpy to Python, inf to ``"inf"``, nan to null).
- :func:`text_section` / :func:`markdown_section` / :func:`regenerate_intro`: the layout of a paper's
  stdout report and of its section of ``docs/REPRODUCTION.md``.
- :class:`FigureWriter`: matplotlib (Agg) and the "save this figure into the plot folder" helper.
- :func:`run_paper`: the body of every module's ``run``: compute, print, write JSON / Markdown / PNGs,
  report early-ended episodes, the files written and the time taken.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Optional, Sequence, TypeVar

import numpy as np

R = TypeVar("R")
"""A paper's result object (whatever its ``compute`` returns)."""


# ----------------------------------------------------------------------------------------------------------
# tables


@dataclass
class Table:
    """A titled table of strings, rendered as fixed-width text or as Markdown.

    :param title: the title (a ``===`` underlined line in text, a ``###`` heading in Markdown)
    :param headers: the column headers
    :param rows: the rows, each a list of cells, as many as ``headers``
    :param notes: lines printed under the table (indented in text, a bullet list in Markdown)
    """

    title: str
    headers: list[str]
    rows: list[list[str]]
    notes: list[str] = field(default_factory=list)

    def text(self) -> str:
        """Fixed-width text: title, underline, left-aligned columns two spaces apart, then the notes."""
        widths = [max(len(r[i]) for r in [self.headers] + self.rows) for i in range(len(self.headers))]

        def line(cells: Sequence[str]) -> str:
            return "  ".join(c.ljust(w) for c, w in zip(cells, widths)).rstrip()

        rule = "  ".join("-" * w for w in widths)
        out = [self.title, "=" * len(self.title), line(self.headers), rule] + [line(r) for r in self.rows]
        out += [f"  {n}" for n in self.notes]
        return "\n".join(out)

    def markdown(self) -> str:
        """A ``###`` heading and a Markdown table (``|`` in cells escaped), then the notes as bullets."""

        def cell(c: str) -> str:
            return c.replace("|", "\\|")

        out = [f"### {self.title}", "", "| " + " | ".join(cell(h) for h in self.headers) + " |",
               "|" + "|".join("---" for _ in self.headers) + "|"]
        out += ["| " + " | ".join(cell(c) for c in r) + " |" for r in self.rows]
        if self.notes:
            out += [""] + [f"- {n}" for n in self.notes]
        return "\n".join(out)


# ----------------------------------------------------------------------------------------------------------
# claims


def claim(claim: str, paper: str, ours: str, verdict: bool | None) -> dict[str, Any]:
    """One checked claim: what is claimed, the paper's words or numbers, ours, and the verdict
    (``True`` pass, ``False`` fail, ``None`` where the paper's wording gives nothing to check against)."""
    return {"claim": claim, "paper": paper, "ours": ours, "pass": verdict}


def verdict(v: bool | None) -> str:
    """``"PASS"``, ``"FAIL"`` or ``"n/a"`` (for ``None``)."""
    return "n/a" if v is None else ("PASS" if v else "FAIL")


def claims_table(title: str, claims: Iterable[dict[str, Any]]) -> Table:
    """The claims (:func:`claim` records) as a Claim / Paper / Ours / Verdict table."""
    return Table(title, ["Claim", "Paper", "Ours", "Verdict"],
                 [[c["claim"], c["paper"], c["ours"], verdict(c["pass"])] for c in claims])


def tie(a: float, b: float, rel: float) -> bool:
    """True when ``a`` and ``b`` agree within ``rel`` of the larger magnitude (both 0 is a tie; an infinite
    value ties only with itself)."""
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= rel * max(abs(a), abs(b))


def lower(a: float, b: float, rel: float) -> bool:
    """``a < b`` by more than a tie (:func:`tie` with ``rel``): a finite value is lower than ``inf``, and
    ``inf`` is lower than nothing; nan compares false."""
    return bool(a < b and not tie(a, b, rel))


def seconds(x: float) -> str:
    """A time in s, 2 decimals; ``inf`` for a response that never settled / converged."""
    return "inf" if math.isinf(x) else f"{x:.2f}"


# ----------------------------------------------------------------------------------------------------------
# JSON


def jsonable(x: Any) -> Any:
    """Plain JSON values: numpy scalars/arrays to floats/lists, dict keys to str, inf to ``"inf"`` (and
    ``"-inf"``), nan to null; anything else unchanged."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        if math.isnan(v):
            return None
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return v
    return x


def results_json(paper: str, title: str, res: dict[str, Any], **extra: Any) -> dict[str, Any]:
    """The JSON document of a results dict: its entries but the raw ``runs`` (trajectories), under the paper
    number, its title and any ``extra`` keys, made :func:`jsonable`."""
    return jsonable({"paper": paper, "title": title, **extra, **{k: v for k, v in res.items() if k != "runs"}})


# ----------------------------------------------------------------------------------------------------------
# report layout


def text_section(heading: str, setup_lines: Sequence[str], tables: Iterable[Table]) -> str:
    """The plain-text report: ``heading`` underlined with dashes, the setup lines, then each table's text
    after an empty line."""
    parts = [heading, "-" * len(heading)] + list(setup_lines)
    for table in tables:
        parts += ["", table.text()]
    return "\n".join(parts)


def regenerate_intro(paper: str, ours: str = "Ours") -> list[str]:
    """The "Regenerate this section with ..." paragraph of a Markdown section (``ours`` is the spelling of
    the "Ours" column the paper's tables use)."""
    return [
        "Regenerate this section (and the numbers and figures) with:",
        "",
        "```",
        f"uavgym reproduce {paper} --markdown FILE [--json FILE] [--plot DIR]",
        "```",
        "",
        f"(or `python -m uavgym.cli reproduce {paper} ...`). Every number under \"{ours}\" comes from that run.",
    ]


def markdown_section(heading: str, intro: Sequence[str], bullets: Sequence[str], tables: Iterable[Table],
                     discussion: Optional[str] = None) -> str:
    """A paper's Markdown section: ``## heading``, the intro lines, the bullets, each table, and the
    discussion (stripped) if given; ends with a newline."""
    out = [f"## {heading}", "", *intro, ""]
    out += [f"- {line}" for line in bullets]
    for table in tables:
        out += ["", table.markdown()]
    if discussion is not None:
        out += ["", discussion.strip()]
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------------------------------------------------
# plots


class FigureWriter:
    """matplotlib with the Agg backend, and PNGs saved into one folder.

    ``plt`` is :mod:`matplotlib.pyplot` (imported on construction, so a run without ``--plot`` never imports
    matplotlib); :meth:`save` lays a figure out tightly, writes ``plot_dir/name`` at ``dpi``, closes it and
    records the path in :attr:`written`.
    """

    def __init__(self, plot_dir: str | os.PathLike[str], dpi: int = 110) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        os.makedirs(plot_dir, exist_ok=True)
        self.plt = plt
        self.plot_dir = os.fspath(plot_dir)
        self.dpi = dpi
        self.written: list[str] = []

    def save(self, fig: Any, name: str) -> None:
        """Write ``fig`` as ``plot_dir/name`` and close it."""
        path = os.path.join(self.plot_dir, name)
        fig.tight_layout()
        fig.savefig(path, dpi=self.dpi)
        self.plt.close(fig)
        self.written.append(path)


# ----------------------------------------------------------------------------------------------------------
# entry point


def run_paper(compute: Callable[[], R], text_report: Callable[[R], str],
              json_report: Callable[[R], dict[str, Any]], markdown_report: Callable[[R], str],
              plot: Callable[[R, str | os.PathLike[str]], list[str]],
              json_path: str | os.PathLike[str] | None = None,
              plot_dir: str | os.PathLike[str] | None = None,
              markdown_path: str | os.PathLike[str] | None = None,
              terminated: Optional[Callable[[R], list[str]]] = None) -> int:
    """The body of a paper module's ``run``: compute, print the text report, write the requested files.

    :param compute: runs the experiments and returns the results
    :param text_report: results -> the stdout report
    :param json_report: results -> the JSON document (written with indent 2 and a final newline)
    :param markdown_report: results -> the Markdown section
    :param plot: (results, folder) -> the PNG paths it wrote
    :param json_path: write the JSON here (skipped when None); likewise ``markdown_path`` and ``plot_dir``
    :param terminated: results -> ``"where: why"`` for each episode that ended early, printed as a warning
    :return: 0 (failed claims are findings, not errors)
    """
    start = time.perf_counter()
    res = compute()
    print(text_report(res))
    written: list[str] = []
    if json_path is not None:
        with open(json_path, "w", encoding="utf-8") as fh:
            json.dump(json_report(res), fh, indent=2)
            fh.write("\n")
        written.append(os.fspath(json_path))
    if markdown_path is not None:
        with open(markdown_path, "w", encoding="utf-8") as fh:
            fh.write(markdown_report(res))
        written.append(os.fspath(markdown_path))
    if plot_dir is not None:
        written += plot(res, plot_dir)
    ended = terminated(res) if terminated is not None else []
    if ended:
        print("\nWARNING: episodes ended early: " + "; ".join(ended))
    print(f"\n{len(written)} file(s) written" + (": " + ", ".join(written) if written else ""))
    print(f"done in {time.perf_counter() - start:.1f} s")
    sys.stdout.flush()
    return 0
