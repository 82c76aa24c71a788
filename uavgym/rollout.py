"""Run controllers through episodes of an env and record what the metrics need.

:func:`rollout_batch` is the one simulation loop: controllers, each on its own seeds, as the copies of one
batch of the env's plant; :func:`rollout` is its one-episode case (one controller, one seed). The evaluator
(:func:`uavgym.evaluation.evaluate`), every reproduction (:func:`baselines.reproduction.runner.simulate`)
and the tests run their episodes through it, and each env's ``episode_metrics`` reads its records.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np
from gymnasium.utils import seeding

from uavgym.control import Controller, Measurement

Record = dict[str, Any]
"""One copy's episode (see :func:`rollout_batch` for its keys)."""

DEFAULT_RECORD = ("disturbance_estimate",)
"""What a controller's record holds by default: its disturbance estimate, when it has one."""


def rollout(env: Any, controller: Controller, seed: int | None = None, exact_inputs: bool = False) -> Record:
    """One episode of ``controller`` (built for one copy) on the single env ``env``, reset with ``seed``:
    :func:`rollout_batch` with one controller on one seed (its record; ``exact_inputs`` as there)."""
    return rollout_batch(env, [controller], [[seed]], exact_inputs=exact_inputs)[0][0]


def rollout_batch(env: Any, controllers: Sequence[Controller], seeds: Sequence[Sequence[int | None]],
                  record: Sequence[Sequence[str]] | None = None, exact_inputs: bool = False,
                  on_step: Callable[[int], None] | None = None) -> list[list[Record]]:
    """Every controller on its own seeds, all at once as the copies of the env's batch, recorded copy by copy.

    The copies of ``controllers[0]`` come first (one per seed of ``seeds[0]``), then those of the next
    controller, and so on; copy ``i`` is the single env after ``reset(seed=s_i)``, stepped exactly as
    ``env.step`` steps it: the controller sees only the measurement of its own copies, its physical command
    ``u`` goes through the env's float32 action space, ``a = float32(clip(normalize(u), -1, 1))``, and the
    plant gets ``denormalize(a)`` (with ``exact_inputs``: ``u`` itself). Copies do not depend on each other,
    so a copy's record is the same whatever shares its batch, bit for bit.

    Copies end at different steps (a copy terminates when it leaves the env's envelope, else it is truncated
    at the scenario's duration): the batch steps until every copy has ended; an ended copy is restarted,
    given the centre of its input range and no longer recorded.

    Each record holds:

    - ``time`` (K+1,) and every truth key of the batch (``tracking_error``, ``state``, ...): the reset
      sample first, then one sample after every control period;
    - ``commanded_input`` (the controller's own output), ``reward`` and every key only the step info has
      (``applied_input``, ``saturated``: the env's own mask of inputs at their limit, ...): (K, ...), one row
      per control period;
    - each recorded controller attribute after every ``act``, (K, ...); ``disturbance_estimate`` is stored
      as ``estimate`` with ``estimate_time`` (the measurement times it was made at);
    - ``termination`` (the env's reason text, or None when truncated) and ``steps`` (K).

    :param env: a single uavgym env or a native vector env (its plant's batch is stepped, not its
        ``step``, and is left at the batch's last step: reset the env before using it again), with one copy
        per seed
    :param controllers: batch-first controllers, controller ``j`` built for ``len(seeds[j])`` copies
    :param seeds: per controller, its episode seeds (None: a random one)
    :param record: per controller, the attributes to record (default: ``disturbance_estimate`` where the
        controller has one)
    :param exact_inputs: give the plant the controller's physical command as it is, not through the
        env's float32 action space
    :param on_step: called with the number of steps done after every step of the batch (for progress)
    :return: per controller, one record per seed
    """
    base = env.unwrapped
    batch, reasons = base.batch, base.termination_reasons
    seeds = [list(s) for s in seeds]
    if len(seeds) != len(controllers):
        raise ValueError(f"give one list of seeds per controller: {len(controllers)} controller(s), "
                         f"{len(seeds)} list(s)")
    if record is None:
        record = [[a for a in DEFAULT_RECORD if hasattr(c, a)] for c in controllers]
    elif len(record) != len(controllers):
        raise ValueError(f"give one list of attributes to record per controller: {len(controllers)} controller(s), "
                         f"{len(record)} list(s)")
    for c, names in zip(controllers, record):
        missing = [a for a in names if not hasattr(c, a)]
        if missing:
            raise ValueError(f"{type(c).__name__} has no attribute {missing[0]!r} to record")
    if not all(seeds):
        raise ValueError(f"every controller needs at least one seed, got {seeds}")
    flat = [s for block in seeds for s in block]
    n = batch.num_envs
    if len(flat) != n:
        raise ValueError(f"{len(flat)} seed(s) need {len(flat)} copies, the env has {n}")
    spec = batch.spec
    starts = np.cumsum([0] + [len(s) for s in seeds])
    blocks = [slice(int(a), int(b)) for a, b in zip(starts[:-1], starts[1:])]
    whole = len(controllers) == 1
    rngs = [seeding.np_random(None if s is None else int(s))[0] for s in flat]
    batch.reset(rngs, np.arange(n))
    for c, block in zip(controllers, seeds):
        c.reset(seed=block[0])
    samples: dict[str, list[np.ndarray]] = {k: [np.array(v)] for k, v in batch.truth().items()}
    per_step: dict[str, list[np.ndarray]] = {"commanded_input": [], "reward": []}
    step_keys: list[str] = []  # what only the step info has (applied_input, saturated, ...)
    attributes: dict[tuple[int, str], list[np.ndarray]] = {(j, a): [] for j, names in enumerate(record) for a in names}
    times: list[np.ndarray] = []
    idle = spec.denormalize(np.zeros(spec.num_inputs))
    running = np.ones(n, dtype=bool)
    steps = np.zeros(n, dtype=np.int64)
    codes = np.zeros(n, dtype=np.int64)
    k = 0
    with np.errstate(all="ignore"):  # a copy that diverges may overflow on its last step; its record says so
        while running.any():
            m = batch.measurement()
            u = np.concatenate([np.asarray(c.act(m if whole else _rows(m, b))) for c, b in zip(controllers, blocks)])
            for (j, a), store in attributes.items():
                store.append(np.array(getattr(controllers[j], a)))
            times.append(np.array(m.t))  # a batch may reset rows of its time in place
            if exact_inputs:
                command = u.copy()
            else:
                command = spec.denormalize(np.clip(spec.normalize(u), -1.0, 1.0).astype(np.float32).astype(np.float64))
            command[~running] = idle
            reward, code, truncated, info = batch.step(command)
            k += 1
            if on_step is not None:
                on_step(k)
            for key in samples:
                samples[key].append(info[key])
            if k == 1:
                step_keys = [key for key in info if key not in samples and key not in per_step]
                per_step.update({key: [] for key in step_keys})
            for key in step_keys:
                per_step[key].append(info[key])
            per_step["commanded_input"].append(u)
            per_step["reward"].append(np.array(reward, dtype=float))
            ended = running & ((code > 0) | truncated)
            steps[ended], codes[ended] = k, code[ended]
            running &= ~ended
            if ended.any() and running.any():
                rows = np.flatnonzero(ended)
                batch.reset([rngs[i] for i in rows], rows)
    return _records(samples, per_step, attributes, times, blocks, steps, codes, reasons)


def _records(samples: dict[str, list[np.ndarray]], per_step: dict[str, list[np.ndarray]],
             attributes: dict[tuple[int, str], list[np.ndarray]], times: list[np.ndarray], blocks: list[slice],
             steps: np.ndarray, codes: np.ndarray, reasons: Any) -> list[list[Record]]:
    """Cut the batch's stacked samples into one record per copy (see :func:`rollout_batch`)."""
    per_sample = {key: np.stack(v) for key, v in samples.items()}  # (K + 1, N, ...): the reset sample first
    step_tables = {key: np.stack(v) for key, v in per_step.items()}  # (K, N, ...)
    time_table = np.stack(times)
    attribute_tables = {key: np.stack(v) for key, v in attributes.items()}  # (K, copies of its controller, ...)
    out = []
    for j, block in enumerate(blocks):
        runs = []
        for i in range(block.start, block.stop):
            last = int(steps[i])
            rec: Record = {key: value[: last + 1, i].copy() for key, value in per_sample.items()}
            rec.update({key: value[:last, i].copy() for key, value in step_tables.items()})
            for (owner, name), value in attribute_tables.items():
                if owner == j:
                    rec["estimate" if name == "disturbance_estimate" else name] = value[:last, i - block.start].copy()
                    if name == "disturbance_estimate":
                        rec["estimate_time"] = time_table[:last, i].astype(float)
            rec["termination"] = reasons[int(codes[i])] if codes[i] > 0 else None
            rec["steps"] = last
            runs.append(rec)
        out.append(runs)
    return out


def _rows(m: Measurement, rows: slice) -> Measurement:
    """The measurement of copies ``rows`` only."""
    return Measurement(t=m.t[rows], y=m.y[rows], reference=m.reference[rows], last_input=m.last_input[rows],
                       first=m.first[rows])
