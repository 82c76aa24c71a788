"""``uavgym sweep``: a grid of training runs over :class:`RunConfig` fields, hyperparameters and training
seeds, each trial a Ray task, then one table over the training seeds of each configuration.

    uavgym sweep --seeds 0 1 2 --env uavgym/QuadrotorAttitude-v0 --set beta=0.1,0.2 --out sweeps/beta
    uavgym sweep --seeds 0 1 --hyperparams learning_rate=3e-4,1e-3 --out sweeps/lr --address HOST:6379
    uavgym sweep --file sweep.yml --out sweeps/mine           # the same grid as a YAML file
    uavgym sweep --file sweep.yml --out sweeps/mine --report  # only the table of the finished trials

Each trial is what ``uavgym train`` does for its configuration (:func:`agents.training.train`, then the
comparison table of :func:`agents.cli.compare`) in its own run directory ``OUT/<label>``. Rerunning the
same command skips finished trials (``model.zip`` and ``evaluation.json``), resumes the others from their
last checkpoint and starts the rest. The report evaluates every finished trial and the expert it corrects
on the same held-out evaluation seeds and gives, per configuration (everything but the training seed),
the mean of the env's headline metric over training seeds, its change against the expert, each with a
95 % Student-t interval over the training seeds: ``OUT/sweep.md``, ``.csv`` and ``.json``.

A sweep file (read with ``yaml.safe_load``) holds ``seeds`` (a list), ``set`` (RunConfig field -> value
or list of values) and ``hyperparams`` (hyperparameter -> value or list of values); the command line's
``--seeds``, ``--env``, ``--set`` and ``--hyperparams`` are added on top.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import itertools
import json
import math
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from agents.config import RunConfig

SWEEP_FILE_KEYS = ("seeds", "set", "hyperparams", "samples", "search_seed")
"""The top-level keys of a sweep file."""
SET_KEYS = tuple(f.name for f in dataclasses.fields(RunConfig) if f.name not in ("seed", "hyperparams"))
"""The RunConfig fields ``--set`` may vary (the seed is ``--seeds``, hyperparameters ``--hyperparams``)."""
REPORT_STEM = "sweep"


@dataclass
class Trial:
    """One training run of a sweep.

    :param config: the run's configuration (validated)
    :param settings: the swept settings that tell its configuration apart, e.g. ``(("beta", 0.1),)``
    :param name: its run directory's name under the sweep's output directory
    """

    config: RunConfig
    settings: tuple[tuple[str, Any], ...]
    name: str

    @property
    def label(self) -> str:
        """Its configuration for tables: the run's label and the swept settings, without the seed."""
        extra = ", ".join(f"{k}={_text(v)}" for k, v in self.settings)
        return f"{self.config.label} ({extra})" if extra else self.config.label


def _text(value: Any) -> str:
    """A setting's value as written on the command line (``[64, 64]``, ``0.001``)."""
    return json.dumps(value) if isinstance(value, (list, dict)) else str(value)


DISTRIBUTIONS = ("uniform", "loguniform", "randint")
"""The ranges a random search draws from: ``uniform(a,b)``, ``loguniform(a,b)`` (uniform in log a..log b) and
``randint(a,b)`` (an integer from a to b, both included)."""
SIGNIFICANT_DIGITS = 3
"""Digits a drawn real value is rounded to, so that a trial's name holds its value exactly."""


@dataclass(frozen=True)
class Distribution:
    """A range of values for a random search (``--samples N``).

    :param kind: one of :data:`DISTRIBUTIONS`
    :param low: the lower end (> 0 for ``loguniform``)
    :param high: the upper end (> ``low``)
    """

    kind: str
    low: float
    high: float

    def __post_init__(self) -> None:
        if self.kind not in DISTRIBUTIONS:
            raise ValueError(f"unknown distribution {self.kind!r}; use one of {', '.join(DISTRIBUTIONS)}")
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ValueError(f"{self}: needs finite low < high")
        if self.kind == "loguniform" and self.low <= 0:
            raise ValueError(f"{self}: needs low > 0")
        if self.kind == "randint" and not (float(self.low).is_integer() and float(self.high).is_integer()):
            raise ValueError(f"{self}: needs integer ends")

    def __str__(self) -> str:
        return f"{self.kind}({_text(self.low)},{_text(self.high)})"

    def draw(self, rng: np.random.Generator) -> float | int:
        """One value, real values rounded to :data:`SIGNIFICANT_DIGITS` digits.

        :param rng: the search's generator
        """
        if self.kind == "randint":
            return int(rng.integers(int(self.low), int(self.high) + 1))
        if self.kind == "uniform":
            value = rng.uniform(self.low, self.high)
        else:
            value = math.exp(rng.uniform(math.log(self.low), math.log(self.high)))
        return float(f"{value:.{SIGNIFICANT_DIGITS}g}")


_DISTRIBUTION = re.compile(r"^\s*(\w+)\(\s*([^,()]+?)\s*,\s*([^,()]+?)\s*\)\s*$")


def parse_values(item: str, option: str) -> tuple[str, list[Any] | Distribution]:
    """``"beta=0.1,0.2"`` as ``("beta", [0.1, 0.2])``: comma-separated YAML values (``[64,64],[128,128]``
    gives two lists; ``1e-3``, which YAML 1.1 reads as text, is taken as the number), or a range for a
    random search, ``"learning_rate=loguniform(1e-4,1e-3)"`` (:class:`Distribution`).

    :param item: ``key=value[,value...]`` or ``key=kind(low,high)``
    :param option: the option it came from, for the message
    """
    import yaml

    key, sep, text = item.partition("=")
    if not sep or not key:
        raise ValueError(f"{option} takes key=value[,value...] or key=kind(low,high), got {item!r}")
    match = _DISTRIBUTION.match(text)
    if match:
        kind, low, high = match.groups()
        try:
            return key, Distribution(kind, float(low), float(high))
        except ValueError as err:
            raise ValueError(f"{option} {key}: {err}") from None
    try:
        values = yaml.safe_load(f"[{text}]")
    except yaml.YAMLError:
        raise ValueError(f"{option} {key}: cannot read the values {text!r}") from None
    return key, [_number(v) for v in values]


def _number(value: Any) -> Any:
    """A string that reads as a number (YAML 1.1 keeps ``3e-4`` as text) as that number."""
    if isinstance(value, str):
        try:
            return float(value) if any(c in value for c in ".eE") else int(value)
        except ValueError:
            return value
    return value


def _as_values(value: Any, where: str) -> list[Any] | Distribution:
    """A sweep file's entry as an axis: ``{kind: [low, high]}`` is a :class:`Distribution`, a list its values,
    anything else one value."""
    if isinstance(value, dict) and len(value) == 1 and next(iter(value)) in DISTRIBUTIONS:
        (kind, ends), = value.items()
        if not (isinstance(ends, list) and len(ends) == 2):
            raise ValueError(f"{where}: {kind} takes [low, high], got {ends!r}")
        try:
            return Distribution(kind, float(_number(ends[0])), float(_number(ends[1])))
        except (TypeError, ValueError) as err:
            raise ValueError(f"{where}: {err}") from None
    return [_number(v) for v in value] if isinstance(value, list) else [_number(value)]


def read_sweep_file(path: str | Path) -> dict[str, Any]:
    """A sweep file's ``seeds``, ``set`` and ``hyperparams`` (each value a list of the grid's values, or a
    range ``{loguniform: [low, high]}``), and for a random search ``samples`` and ``search_seed``.

    :param path: the YAML file
    """
    import yaml

    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as err:
        raise ValueError(f"cannot read the sweep file {path}: {err.strerror}") from None
    except yaml.YAMLError as err:
        raise ValueError(f"{path} is not valid YAML ({str(err).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path} must hold a mapping with {', '.join(SWEEP_FILE_KEYS)}")
    unknown = sorted(set(data) - set(SWEEP_FILE_KEYS))
    if unknown:
        raise ValueError(f"unknown sweep key {unknown[0]!r} in {path}; a sweep file has {', '.join(SWEEP_FILE_KEYS)}")
    seeds = data.get("seeds", [])
    out: dict[str, Any] = {"seeds": [_number(s) for s in (seeds if isinstance(seeds, list) else [seeds])],
                           "samples": data.get("samples"), "search_seed": data.get("search_seed", 0)}
    for key in ("set", "hyperparams"):
        section = data.get(key) or {}
        if not isinstance(section, dict):
            raise ValueError(f"{path}: {key} must be a mapping of name -> value or list of values")
        out[key] = {str(k): _as_values(v, f"{path}: {key}.{k}") for k, v in section.items()}
    return out


def _combinations(axes: Sequence[tuple[str, str, list[Any] | Distribution]], samples: int | None,
                  search_seed: int) -> list[tuple[Any, ...]]:
    """The sweep's configurations as one value per axis: every combination of the grid, or ``samples``
    distinct draws of a random search (a list axis a uniform choice, a :class:`Distribution` a draw from its
    range), drawn in order from ``numpy.random.default_rng(search_seed)``, so the same command draws the same
    configurations (which is what lets a rerun resume).

    :param axes: ``(section, key, values)`` per axis
    :param samples: configurations of a random search; None for the grid
    :param search_seed: the random search's seed
    """
    ranges = [key for _, key, values in axes if isinstance(values, Distribution)]
    if samples is None:
        if ranges:
            raise ValueError(f"{ranges[0]} is a range ({next(v for _, k, v in axes if k == ranges[0])}); "
                             "a range needs a random search (--samples N)")
        return list(itertools.product(*(values for _, _, values in axes)))
    if not (isinstance(samples, int) and not isinstance(samples, bool) and samples > 0):
        raise ValueError(f"samples must be a positive integer, got {samples!r}")
    if not (isinstance(search_seed, int) and not isinstance(search_seed, bool) and search_seed >= 0):
        raise ValueError(f"search_seed must be an integer >= 0, got {search_seed!r}")
    if not ranges:
        distinct = math.prod(len(values) for _, _, values in axes)
        if samples > distinct:
            raise ValueError(f"{samples} samples asked of a grid of {distinct} configurations; "
                             "give fewer samples, more values or a range")
    rng = np.random.default_rng(search_seed)
    drawn: list[tuple[Any, ...]] = []
    for _ in range(1000 * samples):
        combo = tuple(values.draw(rng) if isinstance(values, Distribution) else values[int(rng.integers(len(values)))]
                      for _, _, values in axes)
        if combo not in drawn:
            drawn.append(combo)
        if len(drawn) == samples:
            return drawn
    raise ValueError(f"could not draw {samples} distinct configurations; widen the ranges or ask fewer samples")


def expand(seeds: Sequence[int], settings: Mapping[str, list[Any] | Distribution],
           hyperparams: Mapping[str, list[Any] | Distribution], samples: int | None = None,
           search_seed: int = 0) -> list[Trial]:
    """The sweep's configurations (the grid's every combination, or ``samples`` draws of a random search),
    each with every seed, as validated trials.

    A key with one value is part of every trial's configuration but not of its label; a key with several
    values (or a range) tells the configurations apart.

    :param seeds: the training seeds
    :param settings: RunConfig field -> values or range (:data:`SET_KEYS`)
    :param hyperparams: hyperparameter (dotted for nested ones, ``policy_kwargs.net_arch``) -> values or range
    :param samples: configurations of a random search; None (the default) for the grid
    :param search_seed: the random search's seed
    :raises ValueError: an unknown key, an empty grid, a bad value (naming the trial's setting)
    """
    for key in settings:
        if key not in SET_KEYS:
            raise ValueError(f"unknown sweep key {key!r}; --set takes RunConfig fields: {', '.join(SET_KEYS)}")
    axes = [("set", k, v) for k, v in settings.items()] + [("hyperparams", k, v) for k, v in hyperparams.items()]
    empty = [k for _, k, v in axes if not isinstance(v, Distribution) and not v]
    if not seeds or empty:
        raise ValueError(f"empty grid: no values for {empty[0] if empty else 'seeds'}")
    for seed in seeds:
        if not (isinstance(seed, int) and not isinstance(seed, bool)):
            raise ValueError(f"seeds must be integers, got {seed!r}")
    from agents.hyperparameters import parse_overrides

    swept = [isinstance(values, Distribution) or len(values) > 1 for _, _, values in axes]
    trials: list[Trial] = []
    for combo in _combinations(axes, samples, search_seed):
        fields: dict[str, Any] = {}
        overrides: list[str] = []
        for (kind, key, _), value in zip(axes, combo):
            if kind == "set":
                fields[key] = value
            else:
                overrides.append(f"{key}={json.dumps(value)}")
        labelled = tuple((key, value) for (_, key, _), value, label in zip(axes, combo, swept) if label)
        for seed in seeds:
            config = RunConfig(**fields, seed=seed, hyperparams=parse_overrides(overrides))
            try:
                config.validate()
            except (TypeError, ValueError) as err:
                where = ", ".join(f"{k}={_text(v)}" for k, v in labelled) or "the base configuration"
                raise ValueError(f"trial {where}, seed {seed}: {err}") from None
            name = re.sub(r"[^A-Za-z0-9=.,_-]+", "", "_".join(f"{k}={_text(v)}" for k, v in labelled) + ("_" if labelled else "")) + f"seed={seed}"
            trials.append(Trial(config, labelled, name))
    names = [t.name for t in trials]
    if len(set(names)) != len(names):
        raise ValueError("two trials of the grid have the same run directory name; give distinct values")
    return trials


def is_finished(run_dir: Path) -> bool:
    """Whether a trial's run directory holds its final model and its evaluation.

    :param run_dir: the trial's run directory
    """
    from agents.controller import MODEL_FILE

    return (run_dir / MODEL_FILE).is_file() and (run_dir / "evaluation.json").is_file()


def run_trial(config: RunConfig, run_dir: str, threads: int) -> dict[str, Any]:
    """Train (or resume from its last checkpoint) one trial and write its comparison table, as
    ``uavgym train`` would; a failure is returned as the error's text, not raised.

    :param config: the trial's configuration
    :param run_dir: its run directory
    :param threads: torch and numba threads (the CPUs the trial was given)
    :return: ``status`` (``done``, ``resumed`` or ``failed``), ``seconds`` and, for a failure, ``error``
    """
    import numba

    from agents.cli import compare
    from agents.training import latest_checkpoint, train

    start = time.time()
    path = Path(run_dir)
    try:
        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
        resume = latest_checkpoint(path) is not None
        if resume:
            saved = RunConfig.load(path)
            if dataclasses.asdict(saved) != dataclasses.asdict(config):
                raise ValueError(f"{path} holds a run of another configuration; move it away or choose another --out")
        train(config, path, resume=resume, progress_bar=False, threads=threads)
        compare(config, path)
    except Exception as err:  # a crashing trial is a failed row; the other trials go on
        return {"status": "failed", "error": f"{type(err).__name__}: {err}".splitlines()[0], "seconds": time.time() - start}
    return {"status": "resumed" if resume else "done", "seconds": time.time() - start}


def _ray_trial(config: RunConfig, run_dir: str) -> dict[str, Any]:
    """:func:`run_trial` with the CPUs Ray assigned to this task as its thread count."""
    import ray

    cpus = ray.get_runtime_context().get_assigned_resources().get("CPU", 1)
    return run_trial(config, run_dir, max(1, int(cpus)))


MAX_TRIALS_PER_CPU = 4
"""The most trials :func:`shared_cpus` lets share one CPU (each holds a torch process in memory)."""


def shared_cpus(cpus: float, trials: int) -> float:
    """CPUs each trial reserves by default: ``min(1, C / T)`` for ``T`` trials on ``C`` CPUs (rounded down to a
    hundredth, at least ``1 / MAX_TRIALS_PER_CPU``).

    A default training run keeps one core busy (SB3's PPO steps the env and updates the network in turn),
    so one CPU per trial is right when there are at least as many CPUs as trials. With fewer, running the
    trials in waves of ``C`` leaves cores idle in the last wave (3 trials on 2 CPUs: two waves, 2x the time of
    one run); giving each ``C / T`` runs them all at once and the operating system shares the cores (1.5x).

    :param cpus: the CPUs of the Ray cluster
    :param trials: the trials to run
    """
    if trials <= 0:
        return 1.0
    return max(1.0 / MAX_TRIALS_PER_CPU, min(1.0, math.floor(100 * cpus / trials) / 100))


def run_sweep(trials: Sequence[Trial], out: Path, cpus_per_trial: float | None = None,
              echo: Callable[[str], None] = print, progress: bool = False) -> dict[str, dict[str, Any]]:
    """Run the unfinished trials as Ray tasks (Ray must be initialised), one line per finished trial.

    :param trials: the sweep's trials
    :param out: the sweep's output directory (trial ``t`` runs in ``out / t.name``)
    :param cpus_per_trial: CPUs Ray reserves for each trial (None: :func:`shared_cpus` of the cluster's CPUs)
    :param echo: where the progress lines go
    :param progress: an overall bar of finished trials on stderr (tqdm), the lines written above it
    :return: trial name -> ``status`` (``skipped``, ``done``, ``resumed``, ``failed``), ``seconds``, ``error``
    """
    import ray

    results: dict[str, dict[str, Any]] = {}
    todo: list[Trial] = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(trials), unit="trial", desc="sweep", file=sys.stderr, dynamic_ncols=True)

    def finished(line: str) -> None:
        """One trial's line (above the bar, which moves on by one)."""
        if bar is None:
            echo(line)
            return
        if echo is print:
            bar.write(line, file=sys.stdout)
        else:
            echo(line)
        bar.update(1)

    for trial in trials:
        if is_finished(out / trial.name):
            results[trial.name] = {"status": "skipped", "seconds": 0.0}
            finished(f"[{len(results)}/{len(trials)}] {trial.name}: finished before, skipped")
        else:
            todo.append(trial)
    if cpus_per_trial is None:
        cpus_per_trial = shared_cpus(ray.cluster_resources().get("CPU", 1.0), len(todo))
    task = ray.remote(_ray_trial).options(num_cpus=cpus_per_trial, max_retries=0)
    pending = {task.remote(trial.config, str((out / trial.name).resolve())): trial for trial in todo}
    try:
        while pending:
            (ref,), _ = ray.wait(list(pending), num_returns=1)
            trial = pending.pop(ref)
            try:
                result = ray.get(ref)
            except Exception as err:  # the worker died (killed, out of memory): a failed row too
                result = {"status": "failed", "error": f"{type(err).__name__}: {err}".splitlines()[0], "seconds": float("nan")}
            results[trial.name] = result
            tail = f": {result['error']}" if result["status"] == "failed" else ""
            finished(f"[{len(results)}/{len(trials)}] {trial.name}: {result['status']} in {result['seconds']:.1f} s{tail}")
    finally:
        if bar is not None:
            bar.close()
    return results


def _interval(values: Sequence[float], confidence: float = 0.95) -> tuple[float, float, float]:
    """Mean and two-sided Student-t interval of ``values`` (the mean for one value; NaN where not finite)."""
    from scipy.special import stdtrit

    v = np.asarray(values, dtype=float)
    mean = float(np.mean(v))
    if not np.all(np.isfinite(v)):
        return mean, float("nan"), float("nan")
    half = float(stdtrit(v.size - 1, 0.5 + confidence / 2) * np.std(v, ddof=1) / math.sqrt(v.size)) if v.size > 1 else 0.0
    return mean, mean - half, mean + half


def report(trials: Sequence[Trial], out: Path, status: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, Any]:
    """Read the finished trials' evaluations, group the trials by configuration, and write ``sweep.md``,
    ``sweep.csv``, ``sweep.json`` into ``out``.

    Each trial's run directory holds the comparison table its training wrote (``evaluation.json``, what
    :func:`agents.cli.compare` computes, as ``uavgym train`` does): every model-based controller of the env
    (``baselines.EXPERTS``) and the trained policy on the trial's held-out evaluation seeds, so the trials of
    a configuration and their experts share those seeds and nothing is evaluated twice (nor in the driver:
    the report of a large sweep costs no simulation). A trial's value is the mean of the env's headline
    metric over the evaluation seeds; its changes are the relative differences from the mean of the expert
    it corrects and of the best rival (the env's other model-based controller with the lowest mean) on the
    same seeds; each configuration gives the mean of these over its training seeds with a 95 % Student-t
    interval. An evaluation of other seeds or another scenario than the trial's configuration (a directory
    copied from elsewhere) is a failed row.

    :param trials: the sweep's trials
    :param out: the sweep's output directory
    :param status: trial name -> the result of :func:`run_sweep` (failed trials keep their error)
    :return: the JSON document written to ``sweep.json``
    """
    from baselines import EXPERTS
    from uavgym.evaluation import scenario_of

    status = dict(status or {})
    rows: dict[str, dict[str, Any]] = {}
    for trial in trials:
        c = trial.config
        rows[trial.name] = row = {"label": trial.label, "seed": c.seed, "run_dir": trial.name}
        if not is_finished(out / trial.name):
            error = status.get(trial.name, {}).get("error", "not run yet")
            row.update(status="failed" if trial.name in status else "missing", error=error)
            continue
        evaluation = json.loads((out / trial.name / "evaluation.json").read_text())
        reference = c.expert if c.residual else "paper"
        if evaluation["seeds"] != list(c.eval_seed_range) or evaluation["scenario"] != scenario_of(c.env_id, c.eval_scenario).name:
            row.update(status="failed", error=f"{trial.name}/evaluation.json is of seeds {evaluation['seeds'][:3]}... on "
                                               f"{evaluation['scenario']!r}, not of this trial's configuration")
            continue
        metric = evaluation["headline_metric"]
        mean = {name: float(np.mean([np.nan if v is None else v for v in m[metric]["values"]]))
                for name, m in evaluation["metrics"].items()}
        rivals = [name for name in EXPERTS.get(c.env_id, {}) if name != reference and np.isfinite(mean.get(name, np.nan))]
        rival = min(rivals, key=mean.__getitem__) if rivals else None
        value, expert = mean[c.label], mean[reference]
        row.update(status="done", env_id=c.env_id, metric=metric, reference=reference, value=value, expert=expert,
                   change=_change(value, expert), rival=rival or "",
                   rival_value=mean[rival] if rival else float("nan"),
                   change_rival=_change(value, mean[rival]) if rival else float("nan"))
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for trial in trials:
        key = (trial.config.env_id, trial.label)
        groups.setdefault(key, []).append(rows[trial.name])
    table = []
    for (env_id, label), members in groups.items():
        done = [r for r in members if r["status"] == "done"]
        entry: dict[str, Any] = {"env_id": env_id, "label": label, "seeds": [r["seed"] for r in done],
                                 "failed": [r["seed"] for r in members if r["status"] != "done"]}
        if done:
            entry.update({k: done[0][k] for k in ("metric", "reference", "expert", "rival", "rival_value")})
            for key in ("value", "change", "change_rival"):
                mean, low, high = _interval([r[key] for r in done])
                entry[key] = {"mean": mean, "low": low, "high": high}
        table.append(entry)
    document = {"groups": table, "trials": list(rows.values())}
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{REPORT_STEM}.md").write_text(to_markdown(document))
    with (out / f"{REPORT_STEM}.csv").open("w", newline="") as fh:
        writer = csv.writer(fh)
        cols = ["label", "seed", "run_dir", "status", "env_id", "metric", "reference", "value", "expert", "change",
                "rival", "rival_value", "change_rival", "error"]
        writer.writerow(cols)
        for row in rows.values():
            writer.writerow([row.get(k, "") for k in cols])
    (out / f"{REPORT_STEM}.json").write_text(json.dumps(_jsonable(document), indent=2) + "\n")
    return document


def _change(value: float, reference: float) -> float:
    """The relative change ``value / reference - 1`` (NaN where the reference is zero or not finite)."""
    return value / reference - 1 if np.isfinite(reference) and reference != 0 else float("nan")


def _jsonable(x: Any) -> Any:
    """Non-finite floats as null, recursively."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_jsonable(v) for v in x]
    return x


def to_markdown(document: Mapping[str, Any]) -> str:
    """The sweep's table: one row per configuration, then one line per failed or missing trial.

    :param document: what :func:`report` returns
    """
    from uavgym.evaluation import _fmt

    lines = ["Mean over training seeds [95 % Student-t interval]; each trial evaluated on the same held-out "
             "evaluation seeds as the expert it corrects and the best other model-based controller (rival).", "",
             "| env (headline metric) | configuration | training seeds | expert | best rival | value "
             "| change against the expert | change against the best rival |",
             "|---|---|---|---:|---:|---:|---:|---:|"]
    for g in document["groups"]:
        if "value" not in g:
            lines.append(f"| `{g['env_id']}` | {g['label']} | none finished | | | | | |")
            continue
        v = g["value"]
        seeds = ", ".join(map(str, g["seeds"])) + (f" ({len(g['failed'])} failed)" if g["failed"] else "")
        rival = f"{_fmt(g['rival_value'])} ({g['rival']})" if g["rival"] else "—"
        lines.append(f"| `{g['env_id']}` ({g['metric']}) | {g['label']} | {seeds} | {_fmt(g['expert'])} ({g['reference']}) "
                     f"| {rival} | {_fmt(v['mean'])} [{_fmt(v['low'])}, {_fmt(v['high'])}] "
                     f"| {_percent(g['change'])} | {_percent(g['change_rival'])} |")
    failed = [t for t in document["trials"] if t["status"] != "done"]
    if failed:
        lines += ["", "Trials without a result:", ""]
        lines += [f"- {t['run_dir']} ({t['label']}, seed {t['seed']}): {t['status']}: {t['error']}" for t in failed]
    return "\n".join(lines) + "\n"


def plot(document: Mapping[str, Any], out: Path) -> Path:
    """``OUT/sweep.png``: one panel per env, a bar per configuration at its mean headline metric over the
    training seeds with its 95 % interval as the error bar, the expert (dashed) and the best rival (dotted) as
    vertical lines. Needs matplotlib (``pip install 'uavgym[plots]'``), imported here with the Agg backend.

    :param document: what :func:`report` returns
    :param out: the sweep's output directory
    """
    from uavgym.extras import require

    require("plots", ("matplotlib",), "the sweep's plot")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    envs: dict[str, list[Mapping[str, Any]]] = {}
    for g in document["groups"]:
        if "value" in g:
            envs.setdefault(g["env_id"], []).append(g)
    fig, axes = plt.subplots(max(1, len(envs)), 1, squeeze=False,
                             figsize=(7.5, 1.2 + sum(0.45 * len(v) + 0.8 for v in envs.values())))
    for ax, (env_id, groups) in zip(axes[:, 0], envs.items()):
        means = np.array([g["value"]["mean"] for g in groups])
        low = np.array([g["value"]["low"] for g in groups])
        high = np.array([g["value"]["high"] for g in groups])
        errors = np.where(np.isfinite(low), [means - low, high - means], 0.0)
        ax.barh(range(len(groups)), means, xerr=errors, color="tab:blue", alpha=0.8, capsize=3)
        ax.set_yticks(range(len(groups)), [g["label"] for g in groups], fontsize=8)
        ax.axvline(groups[0]["expert"], color="k", ls="--", lw=1, label=f"expert ({groups[0]['reference']})")
        if groups[0]["rival"]:
            ax.axvline(groups[0]["rival_value"], color="tab:red", ls=":", lw=1.5, label=f"best rival ({groups[0]['rival']})")
        ax.invert_yaxis()
        ax.set_xlabel(groups[0]["metric"])
        ax.set_title(env_id, fontsize=9)
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    path = out / f"{REPORT_STEM}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _percent(change: Mapping[str, float]) -> str:
    """A relative change's mean and interval in percent (``-50.1 % [-57.0, -43.2]``)."""
    from uavgym.evaluation import _fmt

    if math.isfinite(change["mean"]) and math.isfinite(change["low"]):
        return f"{change['mean'] * 100:+.1f} % [{change['low'] * 100:+.1f}, {change['high'] * 100:+.1f}]"
    return _fmt(change["mean"], sign=True)


def build_parser(prog: str = "uavgym sweep") -> argparse.ArgumentParser:
    """The sweep command's options.

    :param prog: the command's name in usage and error lines
    """
    p = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0], formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=f"--set keys (RunConfig fields): {', '.join(SET_KEYS)}")
    from agents.cli import add_run_arguments

    p.add_argument("--file", metavar="YAML", help="sweep file with seeds, set and hyperparams")
    p.add_argument("--seeds", type=int, nargs="+", default=None, help="training seeds (default: those of --file, else 0)")
    p.add_argument("--set", nargs="+", default=[], metavar="FIELD=V1,V2", help="RunConfig fields and their values")
    p.add_argument("--hyperparams", nargs="+", default=[], metavar="KEY=V1,V2", help="hyperparameters and their values")
    p.add_argument("--samples", type=int, default=None, metavar="N",
                   help="random search: N configurations drawn from the values (a uniform choice) and ranges "
                        "(uniform(a,b), loguniform(a,b), randint(a,b)), each with every seed (default: the whole grid)")
    p.add_argument("--search-seed", type=int, default=None, metavar="S",
                   help="the random search's seed (default: 0, or the sweep file's); the same seed draws the same trials")
    p.add_argument("--out", required=True, metavar="DIR", help="the sweep's directory: one run directory per trial, the report")
    p.add_argument("--address", default=None, help="Ray cluster address (HOST:PORT or auto; default: a local Ray with this machine's cores)")
    p.add_argument("--cpus-per-trial", type=float, default=None,
                   help="CPUs Ray reserves per trial (default: min(1, CPUs / trials), so that all trials share the cores "
                        "when there are more trials than CPUs)")
    p.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local Ray (default: all; not with --address)")
    p.add_argument("--no-progress", action="store_true", help="no overall progress bar on stderr")
    p.add_argument("--report", action="store_true", help="only write the report of the finished trials; train nothing")
    add_run_arguments(p.add_argument_group("uavgym train's options, fixed for every trial (= --set FIELD=VALUE)"), defaults=False)
    return p


def trials_from_args(args: argparse.Namespace) -> list[Trial]:
    """The trials of the command line (and its sweep file); a ValueError for bad input.

    :param args: the parsed command line
    """
    grid: dict[str, Any] = (read_sweep_file(args.file) if args.file else
                            {"seeds": [], "set": {}, "hyperparams": {}, "samples": None, "search_seed": 0})
    for key in ("samples", "search_seed"):
        if getattr(args, key) is not None:
            grid[key] = getattr(args, key)
    if args.seeds is not None:
        grid["seeds"] = list(args.seeds)
    grid["seeds"] = grid["seeds"] or ([0] if not args.file else [])
    from agents.cli import run_fields

    fixed = run_fields(args)
    grid["set"].update({field: [value] for field, value in fixed.items()})
    for option, section in (("--set", "set"), ("--hyperparams", "hyperparams")):
        for item in getattr(args, option[2:]):
            key, values = parse_values(item, option)
            if section == "set" and key in fixed:
                raise ValueError(f"{key} is given twice, by its own option and by --set; give it once")
            grid[section][key] = values
    return expand(grid["seeds"], grid["set"], grid["hyperparams"], grid["samples"], grid["search_seed"])


def check_address(address: str, timeout: float = 5.0) -> None:
    """Refuse a cluster address that is not ``auto``, ``HOST:PORT`` or ``ray://HOST:PORT``, or whose port
    does not answer within ``timeout`` seconds (Ray itself keeps retrying for minutes).

    :param address: the ``--address`` value
    :param timeout: seconds to wait for the connection
    """
    import socket

    if address == "auto":
        return
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ValueError(f"--address must be HOST:PORT, ray://HOST:PORT or auto, got {address!r}")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as err:
        raise ValueError(f"no Ray cluster answers at {address} ({err.strerror or err}); start one with ray start --head") from None


def main(argv: Sequence[str] | None = None, prog: str = "uavgym sweep") -> int:
    """Run (or resume) a sweep and write its report; bad input gives one line on stderr and exit status 2.

    :param argv: the arguments (default: ``sys.argv[1:]``)
    :param prog: the command's name in usage and error lines
    """
    args = build_parser(prog).parse_args(argv)

    def error(message: str) -> int:
        print(f"{prog}: error: {message}", file=sys.stderr)
        return 2

    try:
        trials = trials_from_args(args)
    except ValueError as err:
        return error(str(err))
    if args.cpus_per_trial is not None and not args.cpus_per_trial > 0:
        return error(f"--cpus-per-trial must be > 0, got {args.cpus_per_trial}")
    out = Path(args.out)
    status: dict[str, dict[str, Any]] = {}
    if not args.report:
        from uavgym.extras import MissingExtra, require

        try:
            require("sweep", ("ray",), "uavgym sweep")
        except MissingExtra as err:
            return error(str(err))
        import ray

        try:
            if args.address:
                check_address(args.address)
        except ValueError as err:
            return error(str(err))
        try:
            if args.address:
                ray.init(address=args.address, log_to_driver=False)
            else:
                ray.init(num_cpus=args.num_cpus, include_dashboard=False, log_to_driver=False)
        except Exception as err:  # ConnectionError, ValueError, ...: whatever Ray says about the address
            return error(f"cannot start Ray{' at ' + args.address if args.address else ''}: {str(err).splitlines()[0] if str(err) else type(err).__name__}")
        print(f"{len(trials)} trials -> {out}")
        try:
            status = run_sweep(trials, out, args.cpus_per_trial, progress=not args.no_progress)
        finally:
            ray.shutdown()
    document = report(trials, out, status)
    print(to_markdown(document))
    print(f"report written to {out}/{REPORT_STEM}.md, .csv, .json")
    from uavgym.extras import MissingExtra

    try:
        print(f"plot written to {plot(document, out)}")
    except MissingExtra as err:
        print(f"no plot: {err}")
    return 1 if any(s["status"] == "failed" for s in status.values()) else 0
