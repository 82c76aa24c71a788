"""Evaluate any set of controllers on one scenario over seeds, with paired comparisons against a reference.

Every controller sees the same seeds, so the same initial states, disturbances and model mismatch; the
change of a metric against the reference controller is computed per seed and summarised by its mean and
a Student-t confidence interval over seeds (a paired comparison). Every controller on every seed runs at
once, as the copies of the plant's native vector env (:func:`uavgym.rollout.rollout_batch`: the same
records as one episode per seed). A held-out perturbation (:mod:`uavgym.perturbations`) may be applied on top of the
scenario. ``uavgym evaluate`` is the CLI.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Collection, Mapping, Sequence, TextIO

import gymnasium as gym
import numpy as np

from uavgym.control import ControllerFactory
from uavgym.perturbations import PERTURBATIONS, check_perturbation, perturb
from uavgym.rollout import rollout_batch


def paired_difference(values: np.ndarray, reference: np.ndarray, confidence: float = 0.95) -> dict[str, float]:
    """Mean of ``values - reference`` over paired seeds with a two-sided Student-t confidence interval.

    :return: ``mean``, ``low``, ``high`` (the interval; equal to the mean for one seed or no spread) and
        ``relative`` (mean difference / mean of the reference; NaN if that is 0 or not finite)
    """
    from scipy.special import stdtrit  # the Student-t quantile (what scipy.stats.t.ppf calls), light to import

    values, reference = np.asarray(values, dtype=float), np.asarray(reference, dtype=float)
    if values.shape != reference.shape or values.ndim != 1 or values.size == 0:
        raise ValueError(f"need two equal-length 1-D samples, got {values.shape} and {reference.shape}")
    with np.errstate(invalid="ignore"):  # inf - inf (neither converged) is NaN on purpose: reported as "—"
        d = values - reference
    mean = float(np.mean(d))
    n = d.size
    if n > 1 and np.all(np.isfinite(d)):
        half = float(stdtrit(n - 1, 0.5 + confidence / 2) * np.std(d, ddof=1) / math.sqrt(n))
    else:
        half = 0.0 if np.all(np.isfinite(d)) else float("nan")
    ref_mean = float(np.mean(reference))
    relative = mean / ref_mean if np.isfinite(ref_mean) and ref_mean != 0 else float("nan")
    return {"mean": mean, "low": mean - half, "high": mean + half, "relative": relative}


@dataclass
class EvaluationResult:
    """Per-seed metric values of each controller, and their paired changes against ``reference``.

    :param perturbation: the held-out perturbation applied on top of ``scenario``, or None
    :param headline_metric: the env's headline metric (its Markdown column comes first), or None
    """

    env_id: str
    scenario: str
    seeds: list[int]
    reference: str
    values: dict[str, dict[str, np.ndarray]]
    trajectories: dict[str, list[dict[str, Any]]] = field(default_factory=dict, repr=False)
    perturbation: str | None = None
    headline_metric: str | None = None

    @property
    def controllers(self) -> list[str]:
        return list(self.values)

    @property
    def metrics(self) -> list[str]:
        """Metric names; a controller without a metric (no observer, say) has NaN for it."""
        return list(next(iter(self.values.values())))

    def summary(self, controller: str, metric: str) -> tuple[float, float]:
        """Mean and sample standard deviation over seeds (NaN spread when a value is missing or infinite)."""
        v = self.values[controller][metric]
        if not np.all(np.isfinite(v)):
            return float(np.mean(v)), float("nan")
        return float(np.mean(v)), float(np.std(v, ddof=1)) if v.size > 1 else 0.0

    def comparison(self, controller: str, metric: str, confidence: float = 0.95) -> dict[str, float]:
        return paired_difference(self.values[controller][metric], self.values[self.reference][metric], confidence)

    def to_markdown(self) -> str:
        """Two tables: mean ± sample standard deviation over seeds per metric, and the paired change against
        the reference (the headline metric's column first)."""
        perturbed = f", perturbation `{self.perturbation}`" if self.perturbation else ""
        head = (f"**{self.env_id}**, scenario `{self.scenario}`{perturbed}, {len(self.seeds)} seeds "
                f"({_seed_text(self.seeds)}); mean ± sample standard deviation over the seeds (n - 1 in the "
                "denominator)\n\n")
        cols = self.metrics
        if self.headline_metric in cols:
            cols = [self.headline_metric] + [m for m in cols if m != self.headline_metric]
        lines = ["| controller | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
        for c in self.controllers:
            cells = []
            for m in cols:
                mean, std = self.summary(c, m)
                spread = len(self.seeds) > 1 and not np.isnan(std)
                cells.append(f"{_fmt(mean)} ± {_fmt(std)}" if spread else _fmt(mean))
            lines.append(f"| {c} | " + " | ".join(cells) + " |")
        table = "\n".join(lines)
        lines = [
            f"Change against `{self.reference}` (paired by seed; mean [95 % CI], relative):",
            "",
            "| controller | " + " | ".join(cols) + " |",
            "|---" * (len(cols) + 1) + "|",
        ]
        for c in self.controllers:
            if c == self.reference:
                continue
            cells = []
            for m in cols:
                d = self.comparison(c, m)
                rel = f" ({d['relative'] * 100:+.0f} %)" if np.isfinite(d["relative"]) else ""
                cells.append(f"{_fmt(d['mean'], sign=True)} [{_fmt(d['low'])}, {_fmt(d['high'])}]{rel}")
            lines.append(f"| {c} | " + " | ".join(cells) + " |")
        return head + table + "\n\n" + "\n".join(lines) + "\n"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready numbers; non-finite values (a run that never settled) become null."""
        out: dict[str, Any] = {
            "env_id": self.env_id,
            "scenario": self.scenario,
            "perturbation": self.perturbation,
            "headline_metric": self.headline_metric,
            "seeds": self.seeds,
            "reference": self.reference,
            "metrics": {},
            "comparison": {},
        }
        for c in self.controllers:
            out["metrics"][c] = {}
            for m in self.metrics:
                mean, std = self.summary(c, m)
                out["metrics"][c][m] = {
                    "mean": _json_float(mean),
                    "std": _json_float(std),
                    "values": [_json_float(x) for x in self.values[c][m]],
                }
            if c != self.reference:
                out["comparison"][c] = {
                    m: {k: _json_float(v) for k, v in self.comparison(c, m).items()} for m in self.metrics
                }
        return out

    def write(self, directory: str | Path) -> list[Path]:
        """Write ``evaluation.md``, ``evaluation.csv`` (one row per controller, metric and seed) and
        ``evaluation.json`` into ``directory``."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        md, cs, js = directory / "evaluation.md", directory / "evaluation.csv", directory / "evaluation.json"
        md.write_text(self.to_markdown())
        with cs.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["controller", "metric", "seed", "value"])
            for c in self.controllers:
                for m in self.metrics:
                    for seed, v in zip(self.seeds, self.values[c][m]):
                        writer.writerow([c, m, seed, repr(float(v))])
        js.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return [md, cs, js]


def _json_float(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def _fmt(x: float, sign: bool = False) -> str:
    if np.isnan(x):
        return "—"
    if not np.isfinite(x):
        return str(x)
    if x == 0:
        return "0"
    text = f"{x:+.3g}" if sign else f"{x:.3g}"
    return text


def _seed_text(seeds: Sequence[int]) -> str:
    if len(seeds) > 1 and list(seeds) == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"seeds {seeds[0]}..{seeds[-1]}"
    return "seeds " + ", ".join(map(str, seeds))


def evaluate(
    env_id: str,
    controllers: Mapping[str, ControllerFactory],
    scenario: str | Any | None = None,
    seeds: Sequence[int] = range(5),
    reference: str | None = None,
    keep_trajectories: bool = False,
    env_kwargs: Mapping[str, Any] | None = None,
    perturbation: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> EvaluationResult:
    """Run each controller for one episode per seed and compute the env's episode metrics.

    Every controller on every seed runs in one batch of the env's native vector env (controller ``j`` on
    seed ``seeds[i]`` is copy ``j len(seeds) + i``, autoreset off; :func:`uavgym.rollout.rollout_batch`),
    which records exactly what one episode per seed of the single env records.

    :param env_id: a plain uavgym env id
    :param controllers: name -> factory ``(spec, num_envs) -> Controller``
    :param scenario: scenario name or object of that env (default: the env's default scenario)
    :param seeds: episode seeds (the same for every controller)
    :param reference: the controller the others are compared with (default: the first)
    :param keep_trajectories: keep the recorded episodes (for plots)
    :param env_kwargs: extra env arguments (``reward``, ``params``, ...)
    :param perturbation: a held-out perturbation (:data:`uavgym.perturbations.PERTURBATIONS`) applied on
        top of the scenario, or None
    :param progress: called after every step of the batch with (steps done, steps of a full episode)
    """
    if not controllers:
        raise ValueError("no controllers to evaluate")
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("need at least one seed")
    reference = reference or next(iter(controllers))
    if reference not in controllers:
        raise ValueError(f"reference {reference!r} is not among the controllers {list(controllers)}")
    base = scenario_of(env_id, scenario, env_kwargs)
    kwargs = dict(env_kwargs or {}, scenario=base if perturbation is None else perturb(base, perturbation))
    env = gym.make(env_id, **kwargs).unwrapped  # its episode_metrics and headline metric
    envs = gym.make_vec(env_id, num_envs=len(controllers) * len(seeds), vectorization_mode="vector_entry_point",
                        autoreset_mode="Disabled", **kwargs)
    built = [factory(envs.control_spec, len(seeds)) for factory in controllers.values()]
    values: dict[str, dict[str, list[float]]] = {}
    trajectories: dict[str, list[dict[str, Any]]] = {}
    total = max(1, round(env.scenario.duration / envs.control_spec.dt))

    def on_step(k: int) -> None:
        progress(k, total)

    runs_of = rollout_batch(envs, built, [seeds] * len(built), on_step=on_step if progress else None)
    for name, runs in zip(controllers, runs_of):
        values[name] = {}
        for trajectory in runs:
            for metric, value in env.episode_metrics(trajectory).items():
                values[name].setdefault(metric, []).append(float(value))
        if keep_trajectories:
            trajectories[name] = runs
    envs.close()
    names: list[str] = []
    for mv in values.values():
        names += [m for m in mv if m not in names]
    nan = [float("nan")] * len(seeds)
    arrays = {c: {m: np.asarray(mv.get(m, nan)) for m in names} for c, mv in values.items()}
    return EvaluationResult(env_id, base.name, seeds, reference, arrays, trajectories, perturbation,
                            getattr(env, "headline_metric", None))


def scenario_of(env_id: str, scenario: str | Any | None = None, env_kwargs: Mapping[str, Any] | None = None) -> Any:
    """The scenario object ``gym.make(env_id, scenario=scenario)`` runs; a KeyError names an unknown scenario
    and lists the env's.

    :param env_id: a plain uavgym env id
    :param scenario: scenario name or object, or None for the env's default scenario
    :param env_kwargs: the env's other arguments
    """
    kwargs = dict(env_kwargs or {})
    if scenario is not None:
        kwargs["scenario"] = scenario
    return gym.make(env_id, **kwargs).unwrapped.scenario


WORDS = {
    "rmse": "RMSE", "rms": "RMS", "ss": "steady-state", "steady": "steady-state", "sdte": "SDTE",
    "settling": "settling time", "dist": "disturbance", "est": "estimate", "max": "max", "abs": "absolute",
    "phi": "φ", "theta": "θ", "psi": "ψ", "alpha": "α", "beta": "β", "mu": "μ",
}
"""Metric-key tokens in words (the others stay as they are)."""
UNITS = {"s": "s", "rad": "rad", "m": "m", "pct": "%", "Nm": "N m", "j": "J", "J": "J"}
"""Metric-key unit suffixes and how a title writes them."""
TITLES = {
    "diverged": "diverged (fraction of seeds)",
    "saturation_intervals": "saturation intervals (count)",
    "rms": "steady-state RMS error, all outputs (rad, m)",
    "max_abs_error": "max absolute error (rad, m)",
}
"""Titles of the metric keys that carry no unit suffix."""


def metric_title(key: str) -> str:
    """A metric key in words with its unit, for plot titles: ``rmse_x_m`` -> ``RMSE x (m)``.

    :param key: a key of an env's ``episode_metrics``
    """
    if key in TITLES:
        return TITLES[key]
    tokens = key.split("_")
    unit = UNITS.get(tokens[-1]) if len(tokens) > 1 else None
    words = " ".join(WORDS.get(t, t) for t in (tokens[:-1] if unit else tokens))
    return f"{words} ({unit})" if unit else words


def plot(result: EvaluationResult, directory: str | Path) -> list[Path]:
    """``metrics.png``: one panel per metric in a grid (four to a row), titled in words with its unit, a bar
    per controller at its mean over the seeds with an error bar of +- one sample standard deviation (a metric
    that is infinite for a controller, one that never settled, is marked instead of drawn);
    ``tracking_error.png``: the tracking-error norm of every controller on the first seed (when trajectories
    were kept). Needs matplotlib (``pip install 'uavgym[plots]'``), imported here with the Agg backend.

    :param result: what :func:`evaluate` returned
    :param directory: where the PNG files go (created if missing)
    """
    from uavgym.extras import require

    require("plots", ("matplotlib",), "--plot")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    metrics = result.metrics
    if result.headline_metric in metrics:  # first, as in the tables
        metrics = [result.headline_metric] + [m for m in metrics if m != result.headline_metric]
    columns = min(4, len(metrics))
    rows = math.ceil(len(metrics) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.4 * columns, 2.9 * rows + 0.9), squeeze=False)
    names = result.controllers
    for ax, metric in zip(axes.flat, metrics):
        means = np.array([result.summary(c, metric)[0] for c in names])
        spreads = np.array([result.summary(c, metric)[1] for c in names])
        finite = np.isfinite(means)
        x = np.arange(len(names))
        ax.bar(x[finite], means[finite], yerr=np.nan_to_num(spreads[finite]), capsize=3, color="tab:blue")
        for i in np.flatnonzero(~finite):
            ax.annotate("never" if means[i] > 0 else "n/a", (x[i], 0), ha="center", va="bottom", fontsize=8,
                        color="tab:red")
        ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
        ax.set_title(metric_title(metric), fontsize=9)
        ax.tick_params(axis="y", labelsize=8)
    for ax in list(axes.flat)[len(metrics):]:
        ax.set_visible(False)
    perturbed = f", perturbation {result.perturbation}" if result.perturbation else ""
    fig.suptitle(f"{result.env_id}, scenario {result.scenario}{perturbed}: mean over {len(result.seeds)} seeds "
                 f"({_seed_text(result.seeds)}); error bars: ± one sample standard deviation over the seeds; "
                 "\"never\": the metric is infinite (the controller never got there)", fontsize=9, wrap=True)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    paths.append(directory / "metrics.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    if result.trajectories:
        fig, ax = plt.subplots(figsize=(8, 3.5))
        for name, runs in result.trajectories.items():
            tr = runs[0]
            ax.plot(tr["time"], np.linalg.norm(tr["tracking_error"], axis=1), label=name, lw=1)
        ax.set_yscale("log")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("tracking-error norm (rad or m)")
        ax.set_title(f"{result.env_id} / {result.scenario}{perturbed}: tracking error, seed {result.seeds[0]}",
                     fontsize=10)
        ax.legend(fontsize=8)
        fig.tight_layout()
        paths.append(directory / "tracking_error.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
    return paths


class ProgressLine:
    """Progress of a long evaluation on ``stream``: on a terminal one line rewritten in place, otherwise a
    line at every tenth of the episode.

    :param label: what is running (shown first)
    :param stream: where to write (default: stderr)
    """

    def __init__(self, label: str, stream: TextIO | None = None) -> None:
        self.label, self.stream = label, stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.shown = -1

    def __call__(self, done: int, total: int) -> None:
        """Report ``done`` of ``total`` steps."""
        tenth = min(10, 10 * done // total)
        if tenth == self.shown:
            return
        self.shown = tenth
        end = "\r" if self.tty and tenth < 10 else "\n"
        print(f"{self.label}: {10 * tenth:3d} % of the episode ({min(done, total)}/{total} steps)", end=end,
              file=self.stream, flush=True)


def resolve_controllers(env_id: str, names: Sequence[str]) -> dict[str, ControllerFactory]:
    """Turn CLI names into factories, keyed by their labels (:func:`controller_labels`): expert names from
    ``baselines``, training run directories (which import ``agents``, and so torch, only then), or custom
    controllers as ``module:Class`` or ``file.py:Class`` (a factory ``(spec, num_envs)``). A ValueError
    names an unknown controller, a missing run directory, a run of another env or a controller given twice.

    :param env_id: the plain env id
    :param names: what the command line gave
    """
    from baselines import EXPERTS, base_env_id, controller_names
    from uavgym.control import resolve

    table = EXPERTS.get(base_env_id(env_id), {})
    factories: list[ControllerFactory] = []
    for name in names:
        if name in table:
            factories.append(resolve(table[name]))
        elif Path(name).is_dir():
            from agents.config import RunConfig
            from agents.policy import controller_factory

            trained_on = RunConfig.load(name).env_id
            if trained_on != base_env_id(env_id):
                raise ValueError(f"run directory {name!r} was trained on {trained_on}, not on {env_id} (choose it with --env)")
            factories.append(controller_factory(name))
        elif ":" in name:
            factory = resolve(name)
            if not callable(factory):
                raise ValueError(f"custom controller {name!r} is not a class or factory (spec, num_envs) -> Controller")
            factories.append(factory)
        elif _looks_like_path(name):
            raise ValueError(f"run directory {name!r} does not exist")
        else:
            raise ValueError(
                f"unknown controller {name!r}: not an expert of {env_id} ({', '.join(controller_names(env_id))}), "
                "not a training run directory and not a custom module:Class"
            )
    return dict(zip(controller_labels(names, table), factories))


def controller_labels(names: Sequence[str], experts: Collection[str] = ()) -> list[str]:
    """One distinct table label per controller of the command line: an expert's name; a run directory's
    shortest trailing path that no other controller's label shares (``runs/a/tiny`` and ``runs/b/tiny``
    become ``a/tiny`` and ``b/tiny``; a lone ``runs/a/tiny`` is ``tiny``); a custom ``module:Class``'s class
    name, or the whole target where that is taken. A ValueError names a controller given twice.

    :param names: what the command line gave
    :param experts: the env's expert names (the other names are run directories or custom targets)
    """
    keys: list[str] = []
    candidates: list[list[str]] = []  # each controller's possible labels, shortest first
    for name in names:
        if name in experts:
            key, options = name, [name]
        elif ":" in name:
            key, options = name, [name.rsplit(":", 1)[1], name]
        else:
            path = Path(name).expanduser().resolve()
            key = str(path)
            options = [Path(*path.parts[-depth:]).as_posix() for depth in range(1, len(path.parts) + 1)]
        if key in keys:
            raise ValueError(f"controller {name!r} is given twice")
        keys.append(key)
        candidates.append(options)
    level = [0] * len(names)
    while True:
        labels = [options[k] for options, k in zip(candidates, level)]
        clashing = [i for i, label in enumerate(labels) if labels.count(label) > 1]
        if not clashing:
            return labels
        longer = [i for i in clashing if level[i] + 1 < len(candidates[i])]
        if not longer:
            a, b = clashing[:2]
            raise ValueError(f"controllers {names[a]!r} and {names[b]!r} would both be labelled {labels[a]!r}")
        for i in longer:
            level[i] += 1


def _looks_like_path(name: str) -> bool:
    """Whether a controller name was meant as a directory (it has a path separator or starts with . or ~)."""
    return "/" in name or "\\" in name or name.startswith((".", "~"))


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
    parser.add_argument("--out", metavar="DIR",
                        help="write evaluation.md/.csv/.json into DIR (into DIR/<perturbation>/ with --perturb)")
    parser.add_argument("--plot", metavar="DIR",
                        help="write comparison plots into DIR (DIR/<perturbation>/ each); needs uavgym[plots]")
    parser.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")


def _plan(args: argparse.Namespace) -> tuple[dict[str, ControllerFactory], list[str | None], str | None]:
    """The controllers (by label), the perturbations and the reference's label of a CLI call, every argument
    checked before anything runs (a ValueError, KeyError or :class:`uavgym.extras.MissingExtra` names the
    first bad one)."""
    if args.env not in gym.registry:
        raise ValueError(f"unknown env id {args.env!r}")
    if "-Residual-" in args.env:
        raise ValueError(f"give the plain env id (the controllers act on the plain env), got {args.env!r}")
    if args.seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {args.seeds}")
    if args.seed_start < 0:
        raise ValueError(f"--seed-start must be >= 0, got {args.seed_start}")
    scenario_of(args.env, args.scenario)
    perturbations: list[str | None] = [check_perturbation(name) for name in args.perturb or []] or [None]
    if args.plot:
        from uavgym.extras import require

        require("plots", ("matplotlib",), "--plot")
    from baselines import controller_names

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
    import uavgym  # noqa: F401
    from uavgym.extras import MissingExtra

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
