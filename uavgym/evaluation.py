"""Evaluate any set of controllers on one scenario over seeds, with paired comparisons against a reference.

Every controller sees the same seeds, so the same initial states, disturbances and model mismatch; the
change of a metric against the reference controller is computed per seed and summarised by its mean and
a Student-t confidence interval over seeds (a paired comparison). Every controller on every seed runs at
once, as the copies of the plant's native vector env (:func:`uavgym.rollout.rollout_batch`: the same
records as one episode per seed), or the controllers in blocks over worker processes (``jobs``). A held-out
perturbation (:mod:`uavgym.perturbations`) may be applied on top of the scenario. ``uavgym evaluate``
(:mod:`harness.evaluate`) is the command line over it.
"""

from __future__ import annotations

import csv
import json
import math
import multiprocessing
import sys
import traceback
from dataclasses import dataclass, field
from functools import partial
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence, TextIO

import gymnasium as gym
import numpy as np

from uavgym.control import ControllerFactory
from uavgym.perturbations import perturb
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
    jobs: int = 1,
) -> EvaluationResult:
    """Run each controller for one episode per seed and compute the env's episode metrics.

    Every controller on every seed runs in one batch of the env's native vector env (controller ``j`` on
    seed ``seeds[i]`` is copy ``j len(seeds) + i``, autoreset off; :func:`uavgym.rollout.rollout_batch`),
    which records exactly what one episode per seed of the single env records. With ``jobs > 1`` the
    controllers are split, in their order, into ``min(jobs, len(controllers))`` blocks of sizes differing by
    at most one, and each block runs as such a batch in its own worker process (forked from this one, so
    the factories need not be picklable); since every copy's arithmetic is row-wise, the numbers are the
    same as with ``jobs=1``.

    :param env_id: a plain uavgym env id
    :param controllers: name -> factory ``(spec, num_envs) -> Controller``
    :param scenario: scenario name or object of that env (default: the env's default scenario)
    :param seeds: episode seeds (the same for every controller)
    :param reference: the controller the others are compared with (default: the first)
    :param keep_trajectories: keep the recorded episodes (for plots)
    :param env_kwargs: extra env arguments (``reward``, ``params``, ...)
    :param perturbation: a held-out perturbation (:data:`uavgym.perturbations.PERTURBATIONS`) applied on
        top of the scenario, or None
    :param progress: called after every step of the batch with (steps done, steps of a full episode); with
        workers, the steps done by the slowest
    :param jobs: worker processes (1: everything in this process; more needs the ``fork`` start method of
        Linux and macOS)
    """
    if not controllers:
        raise ValueError("no controllers to evaluate")
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("need at least one seed")
    reference = reference or next(iter(controllers))
    if reference not in controllers:
        raise ValueError(f"reference {reference!r} is not among the controllers {list(controllers)}")
    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)) or jobs < 1:
        raise ValueError(f"jobs must be a positive integer, got {jobs!r}")
    if jobs > 1 and "fork" not in multiprocessing.get_all_start_methods():
        raise ValueError("jobs > 1 needs the 'fork' start method, which this platform lacks; use jobs=1")
    base = scenario_of(env_id, scenario, env_kwargs)
    kwargs = dict(env_kwargs or {}, scenario=base if perturbation is None else perturb(base, perturbation))
    env = gym.make(env_id, **kwargs).unwrapped  # its episode_metrics and headline metric
    blocks = [partial(_run_block, env, env_id, kwargs, block, seeds, keep_trajectories)
              for block in _split(controllers, int(jobs))]
    parts = [blocks[0](progress)] if len(blocks) == 1 else _in_forked_processes(blocks, progress)
    values: dict[str, dict[str, list[float]]] = {}
    trajectories: dict[str, list[dict[str, Any]]] = {}
    for block_values, block_trajectories in parts:
        values.update(block_values)
        trajectories.update(block_trajectories)
    names: list[str] = []
    for mv in values.values():
        names += [m for m in mv if m not in names]
    nan = [float("nan")] * len(seeds)
    arrays = {c: {m: np.asarray(mv.get(m, nan)) for m in names} for c, mv in values.items()}
    return EvaluationResult(env_id, base.name, seeds, reference, arrays, trajectories, perturbation,
                            getattr(env, "headline_metric", None))


BlockResult = tuple[dict[str, dict[str, list[float]]], dict[str, list[dict[str, Any]]]]
"""What one batch of controllers gives: per controller, each metric's values over the seeds, and (when
kept) the recorded episodes."""


def _split(controllers: Mapping[str, ControllerFactory], jobs: int) -> list[dict[str, ControllerFactory]]:
    """The controllers in ``min(jobs, len(controllers))`` consecutive blocks, sizes differing by at most one."""
    items = list(controllers.items())
    count = min(jobs, len(items))
    sizes = [len(items) // count + (i < len(items) % count) for i in range(count)]
    bounds = np.cumsum([0] + sizes)
    return [dict(items[a:b]) for a, b in zip(bounds[:-1], bounds[1:])]


def _run_block(env: Any, env_id: str, kwargs: Mapping[str, Any], controllers: Mapping[str, ControllerFactory],
               seeds: list[int], keep_trajectories: bool, progress: Callable[[int, int], None] | None) -> BlockResult:
    """The controllers on every seed as one batch of the vector env, and ``env``'s episode metrics of each
    recorded episode (``env``: the single env made with the same arguments ``kwargs``)."""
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
    return values, trajectories


def _in_forked_processes(tasks: Sequence[Callable[[Callable[[int, int], None] | None], BlockResult]],
                         progress: Callable[[int, int], None] | None) -> list[BlockResult]:
    """Each task in a process forked from this one (nothing of the task is pickled, only its result), the
    results in the tasks' order. ``progress`` gets the steps done by the slowest task; a task's exception
    is raised here, and the other workers are stopped."""
    context = multiprocessing.get_context("fork")
    pipes, workers = [], []
    try:
        for task in tasks:
            receiver, sender = context.Pipe(duplex=False)
            worker = context.Process(target=_worker, args=(task, sender, progress is not None), daemon=True)
            worker.start()
            sender.close()
            pipes.append(receiver)
            workers.append(worker)
        results: list[BlockResult | None] = [None] * len(tasks)
        steps = [0] * len(tasks)
        pending = {pipe: i for i, pipe in enumerate(pipes)}
        while pending:
            for pipe in wait(list(pending)):
                i = pending[pipe]
                try:
                    kind, payload = pipe.recv()
                except EOFError:
                    workers[i].join()
                    raise RuntimeError(f"evaluation worker {i} ended without a result "
                                       f"(exit code {workers[i].exitcode})") from None
                if kind == "step":
                    steps[i], total = payload
                    progress(min(steps), total)
                elif kind == "error":
                    raise payload
                else:
                    results[i] = payload
                    del pending[pipe]
        return results
    except BaseException:
        for worker in workers:
            worker.terminate()
        raise
    finally:
        for worker in workers:
            worker.join()
        for pipe in pipes:
            pipe.close()


def _worker(task: Callable[[Callable[[int, int], None] | None], BlockResult], sender: Connection,
            report_progress: bool) -> None:
    """Run ``task`` in a worker and send ``("step", (done, total))`` messages (when asked), then
    ``("result", its result)`` or ``("error", the exception)``."""
    try:
        def step(done: int, total: int) -> None:
            sender.send(("step", (done, total)))

        sender.send(("result", task(step if report_progress else None)))
    except BaseException as err:  # noqa: BLE001  (re-raised in the parent)
        try:
            sender.send(("error", err))
        except Exception:  # an exception that cannot be pickled: its traceback instead
            sender.send(("error", RuntimeError(traceback.format_exc())))
    finally:
        sender.close()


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
