"""The one protocol every effect of a scenario follows: disturbances, gusts, Dryden turbulence, sensor faults,
measurement noise and delay lines.

An effect is batch-first state of N copies with three calls, made by the plant batch
(:class:`uavgym.envs.batch.PlantBatch`) and by nothing else:

- ``reset(rngs, rows)``: new episodes in copies ``rows``; copy ``rows[j]`` draws from ``rngs[j]`` only, so a
  copy of a vector env and a single env seeded alike draw the same numbers;
- ``value(t, rows=None)``: the effect now, shape (N, m), for the copies' times ``t`` (N,) (s); of copies
  ``rows`` only (``t`` then holds their times) if given. A pure function of time (a sinusoid, a step) may
  be asked at any time, e.g. at each RK4 stage; an effect with memory (a gust filter, a noise stream) gives
  its value over the current control period;
- ``advance()``: one control period on, once per batch step, after the period's values were used (nothing
  for a pure function of time).

An effect driven by the plant rather than by time, a delay line (:class:`uavgym.effects.delay.DelayLine`),
has one call more: ``feed(x)``, this period's input (N, m), before ``value``; ``value`` then gives the input
fed d periods ago and ``advance`` takes no argument, as for every other effect. The input is fed apart from
``advance`` (not ``advance(x)`` after ``value``) because a line of d = 0 periods (paper 002's attitude
measurements) gives back, in the same period, the input it was just fed: the input must be in before the
value is read. Its ``reset`` takes the history before t = 0 (the rest input, the initial state) as a third
argument, since that comes from the plant's own draw.

A scenario composes effects as data (frozen specs); the batch builds each spec's state and resets its effects
in a fixed order (the draw order that makes seeds reproduce).
"""

from __future__ import annotations

from typing import Protocol, Sequence, runtime_checkable

import numpy as np


@runtime_checkable
class Effect(Protocol):
    """Batch-first state of one effect over N copies (see the module docstring for the three calls)."""

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """New episodes in copies ``rows``, copy ``rows[j]`` drawing from ``rngs[j]``."""

    def value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The effect (N, m) at the copies' times ``t`` (N,), s (of copies ``rows`` only, if given)."""

    def advance(self) -> None:
        """One control period on (called once per step, after :meth:`value` was used for the period)."""
