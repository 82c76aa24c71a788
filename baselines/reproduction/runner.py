"""How the reproductions run their episodes: many controllers and seeds of one scenario as one batch, and
every batch of every paper in parallel processes.

- :class:`Group`: one controller (a factory and its keyword arguments) on one or more seeds of a scenario:
  what a reproduction asks for. :func:`group` builds one.
- :func:`simulate`: the groups of one scenario as one batch of the env's vector env (copy i is the single
  env after ``reset(seed=seeds[i])``), each group's controller acting on its own copies, through
  :func:`uavgym.rollout.rollout_batch`: one trajectory per copy.
- :class:`Task`: any other piece of work (a function and its arguments), e.g. a bisection that needs the
  result of one run to choose the next.
- :class:`Plan` and :func:`execute`: every group and task of every paper, identical groups run once, groups
  of one scenario packed into one batch, the batches and tasks run longest first on ``jobs`` worker
  processes, one progress line per finished batch or task.

Within a batch, each copy's arithmetic is row-wise, so a copy gives the same numbers whatever else shares
its batch (``tests/test_reproduction_runner.py``).
"""

from __future__ import annotations

import inspect
import os
import pickle
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Sequence

import gymnasium as gym

import uavgym  # noqa: F401  (registers the env ids)
from uavgym.rollout import rollout_batch

Trajectory = dict[str, Any]
"""One copy's episode, as :func:`uavgym.rollout.rollout_batch` records it."""


@dataclass(frozen=True)
class Group:
    """One controller on ``seeds`` of one scenario of ``env_id``.

    :param env_id: a registered uavgym id with a native vector env
    :param scenario: the scenario object the env is made with
    :param factory: ``factory(spec, num_copies, **kwargs)`` builds the controller (a class or a function)
    :param kwargs: its keyword arguments, as sorted ``(name, value)`` pairs
    :param seeds: one copy per seed, seeded like ``env.reset(seed=s)``
    :param record: controller attributes recorded after every ``act`` (``disturbance_estimate`` is stored
        as ``estimate`` with ``estimate_time``; :func:`uavgym.rollout.rollout_batch`)
    :param exact_inputs: the physical command goes to the batch as it is (False: through the env's float32
        action space, exactly as ``env.step`` passes it)
    :param env_kwargs: further keyword arguments of ``gym.make`` (e.g. ``params``), as sorted pairs
    """

    env_id: str
    scenario: Any
    factory: Callable[..., Any]
    kwargs: tuple[tuple[str, Any], ...] = ()
    seeds: tuple[int, ...] = (0,)
    record: tuple[str, ...] = ()
    exact_inputs: bool = True
    env_kwargs: tuple[tuple[str, Any], ...] = ()

    def batch_key(self) -> bytes:
        """Groups with the same key share one batch: same env and arguments, same scenario, same action path."""
        return pickle.dumps((self.env_id, self.scenario, self.env_kwargs, self.exact_inputs))

    def key(self) -> bytes:
        """Identical groups (same key) are run once."""
        return pickle.dumps(self)


def _is_default(factory: Callable[..., Any], name: str, value: Any) -> bool:
    """Whether ``factory``'s signature gives argument ``name`` the default ``value`` (so leaving it out
    builds the same controller)."""
    try:
        p = inspect.signature(factory).parameters.get(name)
    except (TypeError, ValueError):
        return False
    if p is None or p.default is inspect.Parameter.empty or type(p.default) is not type(value):
        return False
    return bool(p.default == value)


def group(env_id: str, scenario: Any, factory: Callable[..., Any], seeds: Sequence[int] = (0,),
          record: Sequence[str] = (), exact_inputs: bool = True, env_kwargs: Mapping[str, Any] | None = None,
          **kwargs: Any) -> Group:
    """A :class:`Group`; ``kwargs`` are the controller's keyword arguments (those equal to the factory's
    defaults are left out, so that the same controller asked for in two ways is one group)."""
    kwargs = {k: v for k, v in kwargs.items() if not _is_default(factory, k, v)}
    return Group(env_id, scenario, factory, tuple(sorted(kwargs.items())), tuple(int(s) for s in seeds),
                 tuple(record), exact_inputs, tuple(sorted((env_kwargs or {}).items())))


def simulate(groups: Sequence[Group]) -> list[list[Trajectory]]:
    """Run ``groups`` (one scenario, one action path) as one batch of the env's vector env, each group's
    controller on its own copies: :func:`uavgym.rollout.rollout_batch` (its records: one trajectory per seed,
    with the group's ``record`` attributes and ``exact_inputs``)."""
    first = groups[0]
    if any(g.batch_key() != first.batch_key() for g in groups):
        raise ValueError("simulate: every group of one batch must have the same env, scenario and action path")
    envs = gym.make_vec(first.env_id, num_envs=sum(len(g.seeds) for g in groups),
                        vectorization_mode="vector_entry_point", scenario=first.scenario, **dict(first.env_kwargs))
    controllers = [g.factory(envs.control_spec, len(g.seeds), **dict(g.kwargs)) for g in groups]
    out = rollout_batch(envs, controllers, [g.seeds for g in groups], record=[g.record for g in groups],
                        exact_inputs=first.exact_inputs)
    envs.close()
    return out


@dataclass(frozen=True)
class Task:
    """Work that is not one batch of groups: ``fn(*args)`` in a worker process (both picklable).

    :param cost: the work's size in control steps, for the longest-first order of :func:`execute`
    """

    fn: Callable[..., Any]
    args: tuple[Any, ...] = ()
    cost: float = 1000.0


@dataclass
class Plan:
    """What one paper needs: named groups (results: one trajectory per seed) and named tasks (results:
    whatever the function returns). :meth:`merge` adds another plan's entries (names must not clash)."""

    groups: dict[str, Group] = field(default_factory=dict)
    tasks: dict[str, Task] = field(default_factory=dict)

    def merge(self, other: "Plan") -> "Plan":
        for name, g in other.groups.items():
            if name in self.groups and self.groups[name].key() != g.key():
                raise ValueError(f"two different groups named {name!r}")
            self.groups[name] = g
        for name, t in other.tasks.items():
            if name in self.tasks and pickle.dumps(self.tasks[name]) != pickle.dumps(t):
                raise ValueError(f"two different tasks named {name!r}")
            self.tasks[name] = t
        return self


PROBE_MARK = "#"
"""Entry names that start with this belong to a sensitivity rerun (``#i.j#name``: probe i, value j)."""


def probe_prefix(probe: int, value: int) -> str:
    """The name prefix of the entries of sensitivity rerun ``probe``, ``value``."""
    return f"{PROBE_MARK}{probe}.{value}{PROBE_MARK}"


def _experiments(users: Sequence[tuple[str, str]]) -> str:
    """``"002 a, b (also 20 sensitivity reruns)"`` or ``"002 sensitivity: c"``: the papers and experiments
    (entry names up to their first ``:``) that a batch or task serves, for the progress line."""
    papers, names, probed, reruns = [], [], [], 0
    for paper, name in users:
        if paper not in papers:
            papers.append(paper)
        if name.startswith(PROBE_MARK):
            reruns += 1
            name = name.split(PROBE_MARK)[2]
            target = probed
        else:
            target = names
        short = name.split(":")[0]
        if short not in target:
            target.append(short)
    if not names:
        return f"{' '.join(papers)} sensitivity: {', '.join(probed)}"
    return f"{' '.join(papers)} {', '.join(names)}" + (f" (also {reruns} sensitivity reruns)" if reruns else "")


def _timed(fn: Callable[..., Any], *args: Any) -> tuple[Any, float, float]:
    """``fn(*args)``, its wall time and the CPU time of this process (s)."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = fn(*args)
    return result, time.perf_counter() - wall, time.process_time() - cpu


def _run_batch(groups: Sequence[Group]) -> tuple[list[list[Trajectory]], float, float]:
    return _timed(simulate, groups)


def _run_task(task: Task) -> tuple[Any, float, float]:
    return _timed(task.fn, *task.args)


def default_jobs() -> int:
    """Worker processes: the CPUs this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def execute(plans: Mapping[str, Plan], jobs: int | None = None, log: Any = sys.stdout) -> dict[str, dict[str, Any]]:
    """Run every plan's groups and tasks; return, per plan name, its results by entry name.

    Identical groups (of any plan) run once; the groups of one scenario form one batch. Batches and tasks
    run longest first (steps x controllers) on ``jobs`` processes (default :func:`default_jobs`; 1 runs them
    here, in order). Each finished batch or task prints one line to ``log`` (None: silent).
    """
    unique: dict[bytes, Group] = {}
    users: dict[bytes, list[tuple[str, str]]] = {}
    for paper, plan in plans.items():
        for name, g in plan.groups.items():
            unique.setdefault(g.key(), g)
            users.setdefault(g.key(), []).append((paper, name))
    batches: dict[bytes, list[bytes]] = {}
    for k, g in unique.items():
        batches.setdefault(g.batch_key(), []).append(k)
    work: list[tuple[float, str, Callable[..., Any], Any, Any]] = []
    for keys in batches.values():
        gs = [unique[k] for k in keys]
        sc = gs[0].scenario
        copies = sum(len(g.seeds) for g in gs)
        label = (f"{_experiments([u for k in keys for u in users[k]])} on '{getattr(sc, 'name', sc)}' "
                 f"({len(gs)} controller run(s), {copies} cop{'y' if copies == 1 else 'ies'})")
        work.append((sc.num_steps * (1.0 + len(gs)), label, _run_batch, gs, ("batch", keys)))
    tasks: dict[bytes, list[tuple[str, str]]] = {}
    for paper, plan in plans.items():
        for name, task in plan.tasks.items():
            tasks.setdefault(pickle.dumps(task), []).append((paper, name))
    for key, names in tasks.items():
        task = plans[names[0][0]].tasks[names[0][1]]
        work.append((task.cost, _experiments(names), _run_task, task, ("task", names)))
    work.sort(key=lambda w: -w[0])
    done_groups: dict[bytes, list[Trajectory]] = {}
    done_tasks: dict[tuple[str, str], Any] = {}
    total = len(work)

    def finish(index: int, item: tuple, result: Any, seconds: float, cpu: float) -> None:
        where = item[4]
        if where[0] == "batch":
            for k, trajectories in zip(where[1], result):
                done_groups[k] = trajectories
        else:
            for name in where[1]:
                done_tasks[name] = result
        if log is not None:
            print(f"[{index}/{total}] {item[1]} ({seconds:.1f} s, CPU {cpu:.1f} s)", file=log, flush=True)

    jobs = default_jobs() if jobs is None else jobs
    if jobs <= 1 or total <= 1:
        for i, item in enumerate(work, 1):
            finish(i, item, *item[2](item[3]))
    else:
        with ProcessPoolExecutor(max_workers=min(jobs, total)) as pool:
            futures = {pool.submit(item[2], item[3]): item for item in work}
            for i, future in enumerate(as_completed(futures), 1):
                finish(i, futures[future], *future.result())
    return {paper: {**{name: done_groups[g.key()] for name, g in plan.groups.items()},
                    **{name: done_tasks[(paper, name)] for name in plan.tasks}}
            for paper, plan in plans.items()}


_ENVS: dict[bytes, Any] = {}


def episode_metrics(env_id: str, scenario: Any, trajectory: Trajectory, **env_kwargs: Any) -> dict[str, float]:
    """The env's own ``episode_metrics`` of one trajectory (one env made per env, scenario and arguments)."""
    key = pickle.dumps((env_id, scenario, sorted(env_kwargs.items())))
    if key not in _ENVS:
        _ENVS[key] = gym.make(env_id, scenario=scenario, **env_kwargs).unwrapped
    return _ENVS[key].episode_metrics(trajectory)


def run_groups(groups: Mapping[str, Group] | Iterable[tuple[str, Group]]) -> dict[str, list[Trajectory]]:
    """Run named groups here, in this process (batches packed as :func:`execute` packs them)."""
    return execute({"": Plan(dict(groups))}, jobs=1, log=None)[""]
