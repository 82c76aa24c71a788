"""Input and measurement delays as batch-first delay lines, usable by every plant (paper 002, eqs. (1)/(3)).

Paper 002 (Sanz, Garcia, Zhong, Albertos, "Predictor-based control of a class of time-delay systems and its
application to quadrotors", IEEE Trans. Ind. Electron., 2017) writes the plant as

    x_dot(t) = A x(t) + B [u(t - h1) + w(t)],      y(t) = x(t - h2),      h = h1 + h2       (1), (3)

A digital controller holds its input over the control period Ts (zero-order hold), so a delay that is a whole
number d = h / Ts of periods is represented exactly by a ring buffer: the value fed at control step k comes
out at step k + d, bit for bit. Delays that are not whole multiples of Ts (within 1e-9 relative) and
negative delays are refused with a ValueError that names the value and the period.

- :func:`delay_steps`: seconds -> whole control periods, or the error.
- :class:`DelayLine`: N copies x m channels, one delay (in periods) per copy and channel, per-copy reset; an
  effect (:mod:`uavgym.effects.protocol`) whose input is fed each period (``feed``, then ``value``, ``advance``).
- :class:`TimeDelay`: a scenario's delays as data: input delay h1 and measurement delay h2 per channel,
  the delays the controller is *told* (``model_input`` / ``model_output``: the delay-mismatch option; the
  plant has h, the controller designs for h_model), and an optional per-copy random factor on the plant's
  delays (rounded to whole periods).
- :class:`TimeDelayState`: the per-copy delays drawn from a :class:`TimeDelay` and the plant's two lines
  (reset together, each fed and read by the plant batch, advanced together).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from uavgym.validation import require_scale_range

REPRESENTABLE_TOL = 1e-9
"""A delay is representable when |h / Ts - round(h / Ts)| <= this (relative to max(1, h / Ts))."""


def delay_steps(delay: float | Sequence[float] | np.ndarray, period: float) -> np.ndarray:
    """Whole control periods in ``delay`` (s), as an int array of the same shape.

    :param delay: one delay or an array of delays (s), each >= 0 and a whole multiple of ``period``
    :param period: control period Ts (s), > 0
    :raises ValueError: for a non-positive period, a negative or non-finite delay, or a delay that is not a
        whole multiple of the period (within :data:`REPRESENTABLE_TOL`)
    """
    if not (np.isfinite(period) and period > 0):
        raise ValueError(f"control period must be a positive number of seconds, got {period!r}")
    h = np.asarray(delay, dtype=float)
    if not np.all(np.isfinite(h)):
        raise ValueError(f"delay must be finite, got {delay!r} s")
    if np.any(h < 0):
        raise ValueError(f"delay must be >= 0 s, got {delay!r} s (a negative delay would need the future)")
    ratio = h / period
    steps = np.rint(ratio)
    if np.any(np.abs(ratio - steps) > REPRESENTABLE_TOL * np.maximum(1.0, ratio)):
        raise ValueError(
            f"delay {delay!r} s is not a whole multiple of the control period {period!r} s "
            f"(ratio {np.round(ratio, 6).tolist()}); a delay line is exact only at whole periods: use a multiple "
            f"of {period!r} s or change the control period"
        )
    return steps.astype(np.int64)


class DelayLine:
    """A batch-first ring buffer on the effect protocol (:mod:`uavgym.effects.protocol`), N copies x m channels:
    what is fed at control step k is the line's value at step k + d, exactly.

    Each period: :meth:`feed` the period's input x_k (N, m), read :meth:`value`, x_{k-d} (N, m), then
    :meth:`advance`. Each copy and channel has its own delay d (whole periods, 0 <= d <= ``capacity``); a line
    of d = 0 gives back the input fed in the same period. Before d values have been fed since a reset, the
    line gives the history it was reset with (the value before t = 0).

    :param num_envs: copies N
    :param channels: channels m per copy
    :param steps: delays in periods, broadcastable to (N, m)
    :param capacity: the largest delay the line will ever hold (default: the largest of ``steps``); per-copy
        delays may be changed later with :meth:`set_steps` up to this
    """

    def __init__(self, num_envs: int, channels: int, steps: int | np.ndarray, capacity: int | None = None) -> None:
        steps_arr = np.broadcast_to(np.asarray(steps, dtype=np.int64), (num_envs, channels)).copy()
        if np.any(steps_arr < 0):
            raise ValueError(f"delay steps must be >= 0, got {np.unique(steps_arr).tolist()}")
        cap = int(steps_arr.max(initial=0)) if capacity is None else int(capacity)
        if cap < steps_arr.max(initial=0):
            raise ValueError(f"capacity {cap} is below the largest delay {int(steps_arr.max())} steps")
        self.num_envs, self.channels, self.capacity = num_envs, channels, cap
        self.length = cap + 1
        self.buffer = np.zeros((num_envs, self.length, channels))
        self.steps = steps_arr
        self.head = np.zeros(num_envs, dtype=np.int64)  # the slot of this period's input, per copy
        self._rows = np.arange(num_envs)
        self._cols = np.arange(channels)[None, :]

    def set_steps(self, rows: Sequence[int] | np.ndarray, steps: np.ndarray) -> None:
        """Change the delays of copies ``rows`` (call :meth:`reset` on them afterwards)."""
        steps = np.asarray(steps, dtype=np.int64)
        if np.any(steps < 0) or np.any(steps > self.capacity):
            raise ValueError(f"delay steps must lie in [0, {self.capacity}], got {np.unique(steps).tolist()}")
        self.steps[np.asarray(rows, dtype=int)] = steps

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int] | np.ndarray,
              history: np.ndarray | float = 0.0) -> None:
        """New episodes in copies ``rows``: their history filled with ``history`` (broadcast to (len(rows), m)),
        the input or the state before t = 0. A line draws nothing (``rngs`` is the protocol's; the delays of a
        scenario are drawn by :class:`TimeDelayState`)."""
        rows = np.asarray(rows, dtype=int)
        fill = np.broadcast_to(np.asarray(history, dtype=float), (rows.size, self.channels))
        self.buffer[rows] = fill[:, None, :]
        self.head[rows] = 0

    def feed(self, x: np.ndarray) -> None:
        """This period's input (N, m) enters the line (call once per period, before :meth:`value`)."""
        self.buffer[self._rows, self.head] = x

    def value(self, t: np.ndarray | None = None, rows: np.ndarray | None = None) -> np.ndarray:
        """Each channel's input from d periods ago (N, m), of copies ``rows`` only if given; a line counts
        periods, so the times ``t`` are not read."""
        r = self._rows if rows is None else np.asarray(rows, dtype=int)
        head, steps = (self.head, self.steps) if rows is None else (self.head[r], self.steps[r])
        read = (head[:, None] - steps) % self.length
        return self.buffer[r[:, None], read, self._cols]

    def advance(self) -> None:
        """One control period on: the next :meth:`feed` writes the next slot."""
        self.head = (self.head + 1) % self.length


@dataclass(frozen=True)
class TimeDelay:
    """A plant's input delay h1 and measurement delay h2 (s), and what the controller is told.

    Each field is one number for every channel or one per channel (the plant's input channels; the
    measurement delay of a channel applies to all state entries of that axis, e.g. an angle and its rate).

    :param input: h1 (s): the input reaches the plant h1 later, ``u(t - h1)`` in (1)
    :param output: h2 (s): the state is measured h2 late, ``y(t) = x(t - h2)`` in (1)
    :param model_input: the h1 the controller is told (s); None = the true h1. With a value, this is the
        delay-mismatch option (the plant has h1, the controller designs for ``model_input``).
    :param model_output: the h2 the controller is told (s); None = the true h2
    :param scale: (lo, hi): each copy's plant delays are the nominal ones times U(lo, hi), rounded to whole
        control periods (the controller keeps the told delays: delay uncertainty)
    """

    input: float | tuple[float, ...] = 0.0
    output: float | tuple[float, ...] = 0.0
    model_input: float | tuple[float, ...] | None = None
    model_output: float | tuple[float, ...] | None = None
    scale: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        for name in ("input", "output", "model_input", "model_output"):
            value = getattr(self, name)
            if value is None:
                continue
            arr = np.asarray(value, dtype=float)
            if not np.all(np.isfinite(arr)) or np.any(arr < 0):
                raise ValueError(f"delay {name} must be finite and >= 0 s, got {value!r}")
        require_scale_range("delay scale", self.scale)

    def _per_channel(self, value: float | tuple[float, ...], channels: int, name: str) -> np.ndarray:
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            return np.full(channels, float(arr))
        if arr.shape != (channels,):
            raise ValueError(f"delay {name} must be one number or {channels} numbers, got {value!r}")
        return arr

    def plant_delays(self, channels: int) -> tuple[np.ndarray, np.ndarray]:
        """Nominal (h1, h2) per channel (s), shape (m,) each."""
        return self._per_channel(self.input, channels, "input"), self._per_channel(self.output, channels, "output")

    def told_delays(self, channels: int) -> tuple[np.ndarray, np.ndarray]:
        """(h1, h2) per channel the controller is told (s)."""
        h1, h2 = self.plant_delays(channels)
        m1 = h1 if self.model_input is None else self._per_channel(self.model_input, channels, "model_input")
        m2 = h2 if self.model_output is None else self._per_channel(self.model_output, channels, "model_output")
        return m1, m2

    def steps(self, period: float, channels: int) -> tuple[np.ndarray, np.ndarray]:
        """Nominal plant delays in whole periods (d1, d2), validated (:func:`delay_steps`)."""
        h1, h2 = self.plant_delays(channels)
        return delay_steps(h1, period), delay_steps(h2, period)

    def told_steps(self, period: float, channels: int) -> tuple[np.ndarray, np.ndarray]:
        """Told delays in whole periods (d1, d2), validated."""
        h1, h2 = self.told_delays(channels)
        return delay_steps(h1, period), delay_steps(h2, period)

    def capacity(self, period: float, channels: int) -> tuple[int, int]:
        """The largest (d1, d2) a copy can draw, for sizing the lines."""
        d1, d2 = self.steps(period, channels)
        hi = self.scale[1]
        return int(np.rint(d1.max(initial=0) * hi)), int(np.rint(d2.max(initial=0) * hi))

    def sample_steps(self, rng: np.random.Generator, period: float, channels: int) -> tuple[np.ndarray, np.ndarray]:
        """One copy's plant (d1, d2) in periods: the nominal ones, or times one U(lo, hi) factor, rounded."""
        d1, d2 = self.steps(period, channels)
        if self.scale == (1.0, 1.0):
            return d1, d2
        factor = rng.uniform(*self.scale)
        return np.rint(d1 * factor).astype(np.int64), np.rint(d2 * factor).astype(np.int64)


class TimeDelayState:
    """The plant side of a :class:`TimeDelay` for N copies: the input line and the measurement line.

    :param spec: the delays
    :param num_envs: copies N
    :param period: control period (s)
    :param channels: input channels m (one delay each)
    :param state_axis: for each state entry, the input channel (axis) whose measurement delay it has
    """

    def __init__(self, spec: TimeDelay, num_envs: int, period: float, channels: int,
                 state_axis: Sequence[int]) -> None:
        self.spec, self.period, self.channels = spec, period, channels
        self.state_axis = np.asarray(state_axis, dtype=int)
        d1, d2 = spec.steps(period, channels)
        cap1, cap2 = spec.capacity(period, channels)
        self.input_line = DelayLine(num_envs, channels, d1, capacity=cap1)
        self.output_line = DelayLine(num_envs, self.state_axis.size, d2[self.state_axis], capacity=cap2)

    @property
    def input_steps(self) -> np.ndarray:
        """Per-copy plant input delays (N, m), periods."""
        return self.input_line.steps

    @property
    def output_steps(self) -> np.ndarray:
        """Per-copy plant measurement delays per channel (N, m), periods."""
        out = np.zeros((self.input_line.num_envs, self.channels), dtype=np.int64)
        out[:, self.state_axis] = self.output_line.steps
        return out

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int], input_history: np.ndarray,
              state_history: np.ndarray) -> None:
        """Redraw the delays of copies ``rows`` (copy ``rows[j]`` from ``rngs[j]``) and reset both lines.

        :param input_history: the input held before t = 0, (len(rows), m) or broadcastable
        :param state_history: the state before t = 0 (the plant was at rest there), (len(rows), n)
        """
        rows = np.asarray(rows, dtype=int)
        if self.spec.scale != (1.0, 1.0):
            for rng, row in zip(rngs, rows):
                d1, d2 = self.spec.sample_steps(rng, self.period, self.channels)
                self.input_line.set_steps([row], d1[None, :])
                self.output_line.set_steps([row], d2[self.state_axis][None, :])
        self.input_line.reset(rngs, rows, input_history)
        self.output_line.reset(rngs, rows, state_history)

    def advance(self) -> None:
        """One control period on, both lines (after the period's inputs were fed and outputs read)."""
        self.input_line.advance()
        self.output_line.advance()
