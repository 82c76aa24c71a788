"""What every paper reproduction (``paperNNN.py``) shares: tables, claims, sensitivity, JSON and plots.

- :class:`Table`: a titled table of strings, rendered as fixed-width text (stdout) or Markdown.
- Claims: :func:`claim` builds one ``{"claim", "paper", "ours", "pass"}`` record, :func:`claims_table`
  renders a list of them, :func:`verdict` spells one verdict; :func:`tie` and :func:`lower` are the
  "A is lower than B, by more than a tie" comparison the claims use, with the one tie tolerance
  :data:`TIE_REL` of all five papers.
- Sensitivity: :class:`Probe` names one of our choices and the values to rerun the claims at;
  :func:`sensitivity_table` lists, per value, the verdicts that flip.
- :func:`jsonable`: plain JSON values (numpy to Python, inf to ``"inf"``, nan to null).
- :func:`text_section` / :func:`markdown_section` / :func:`regenerate_intro`: the layout of a paper's
  stdout report and of its section of ``docs/REPRODUCTION.md``.
- :class:`FigureWriter`: matplotlib (Agg) and the "save this figure into the plot folder" helper.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Optional, Sequence

import numpy as np

TIE_REL = 0.02
"""The tie tolerance of every paper's claims: two numbers closer than this fraction of the larger are a
tie, and a claim "A is lower / faster / less often than B" fails on a tie (our choice; every sensitivity
table reruns the verdicts at half and double)."""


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


def tie(a: float, b: float, rel: float = TIE_REL) -> bool:
    """True when ``a`` and ``b`` agree within ``rel`` of the larger magnitude (both 0 is a tie; an infinite
    value ties only with itself)."""
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= rel * max(abs(a), abs(b))


def lower(a: float, b: float, rel: float = TIE_REL) -> bool:
    """``a < b`` by more than a tie (:func:`tie` with ``rel``): a finite value is lower than ``inf``, and
    ``inf`` is lower than nothing; nan compares false."""
    return bool(a < b and not tie(a, b, rel))


def seconds(x: float) -> str:
    """A time in s, 2 decimals; ``inf`` for a response that never settled / converged."""
    return "inf" if math.isinf(x) else f"{x:.2f}"


# ----------------------------------------------------------------------------------------------------------
# sensitivity


@dataclass(frozen=True)
class Probe:
    """One of our choices a claim may depend on, and the values the sensitivity table reruns the claims at.

    :param field: the name of the choice in the paper module's ``Settings``
    :param label: what it is, with its unit
    :param values: ``(value, where the value comes from)`` pairs, e.g. ``(0.15, "half")``
    :param note: what the probe leaves out and why (printed under the table)
    """

    field: str
    label: str
    values: tuple[tuple[Any, str], ...]
    note: str = ""


def _scaled(value: Any, factor: float) -> Any:
    if isinstance(value, tuple):
        return tuple(_scaled(v, factor) for v in value)
    return round(float(value) * factor, 12)


def probe(field: str, label: str, ours: Any, *others: tuple[Any, str], half: bool = True, double: bool = True,
          note: str = "") -> Probe:
    """A :class:`Probe` at half and double our value (elementwise for a tuple; either can be left out, saying
    why in ``note``), then ``others``."""
    values = ((_scaled(ours, 0.5), "half"),) * half + ((_scaled(ours, 2.0), "double"),) * double
    return Probe(field, label, values + tuple(others), note)


def format_value(value: Any) -> str:
    """A setting's value for a table: numbers with ``:g``, tuples in brackets."""
    if isinstance(value, tuple):
        return "(" + ", ".join(format_value(v) for v in value) + ")"
    if isinstance(value, (int, float, np.floating)):
        return f"{float(value):g}"
    return str(value)


def flat_claims(claims: Mapping[str, Sequence[dict[str, Any]]]) -> list[tuple[str, dict[str, Any]]]:
    """Every claim of a paper with its section name, in report order."""
    return [(section, c) for section, cs in claims.items() for c in cs]


def flipped(base: Mapping[str, Sequence[dict[str, Any]]], other: Mapping[str, Sequence[dict[str, Any]]]) -> list[dict[str, Any]]:
    """The claims whose verdict differs between two runs of the same claims (matched by section and
    position; the claim text is the baseline's)."""
    out = []
    for (section, b), (_, o) in zip(flat_claims(base), flat_claims(other)):
        if b["pass"] != o["pass"]:
            out.append({"section": section, "claim": b["claim"], "ours": b["pass"], "here": o["pass"]})
    return out


def sensitivity_table(paper: str, settings: Any, probes: Sequence[Probe],
                      base: Mapping[str, Sequence[dict[str, Any]]],
                      rerun: Sequence[Sequence[Mapping[str, Sequence[dict[str, Any]]]]]) -> tuple[Table, list[dict[str, Any]]]:
    """The sensitivity table of one paper and its JSON records.

    :param settings: our values (the paper module's ``Settings()``)
    :param probes: the choices varied
    :param base: the claims with our values
    :param rerun: per probe, per value, the same claims rerun with that value
    """
    rows, records = [], []
    total = len(flat_claims(base))
    for p, per_value in zip(probes, rerun):
        for i, ((value, source), claims) in enumerate(zip(p.values, per_value)):
            flips = flipped(base, claims)
            text = "; ".join(f"[{f['section']}] {f['claim']}: {verdict(f['ours'])} -> {verdict(f['here'])}" for f in flips)
            rows.append([f"{p.label} (ours: {format_value(getattr(settings, p.field))})" if i == 0 else "",
                         format_value(value), source, text or "none"])
            records.append({"parameter": p.field, "label": p.label, "ours": getattr(settings, p.field),
                            "value": value, "source": source, "flipped": flips})
    table = Table(f"Paper {paper}, sensitivity: every claim rerun with one of our choices changed",
                  ["Our choice", "Value", "Source of the value", "Verdicts that flip"], rows,
                  notes=[f"Each row reruns all {total} claims above with that one value (everything else ours) "
                         "and lists the verdicts that differ from ours, with the claim table they belong to in brackets."] + [f"{p.label}: {p.note}" for p in probes if p.note])
    return table, records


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
        f"(or `python -m harness reproduce {paper} ...`). Every number under \"{ours}\" comes from that run.",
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
