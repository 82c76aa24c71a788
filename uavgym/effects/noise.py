"""Measurement noise as a batch-first effect: white Gaussian noise on a plant's measured outputs.

The measured outputs at control instant k of an episode are ``y_k = h(x_k) + n_k`` with
``n_k ~ N(0, diag(sigma^2))``, independent across instants and channels (a sensor's wide-band noise sampled at
the control period: the "total RMS noise" figure of a datasheet is sigma).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from uavgym.validation import require_nonnegative


class MeasurementNoiseState:
    """Per-copy noise streams of N copies: copy i's noise at instant k of its episode is sample k of a stream
    started at its reset.

    The noise is a function of (episode, step count) only, so asking for the measurement again, refusing an
    action or stepping a vector env's other copies never moves a copy's stream. Each copy owns a generator
    seeded at reset with one draw from that copy's generator (so copy i of a vector env and a single env
    seeded alike see the same noise) and draws its stream in blocks of :attr:`BLOCK` instants.

    :param sigma: standard deviation per measured output (output units), entries >= 0
    :param num_envs: copies N
    """

    BLOCK = 256

    def __init__(self, sigma: Sequence[float], num_envs: int) -> None:
        require_nonnegative("measurement_noise (standard deviation per output)", sigma)
        self.sigma = np.asarray(sigma, dtype=float)
        self.num_envs = num_envs
        self.rngs: list[np.random.Generator | None] = [None] * num_envs
        self.block = np.zeros((num_envs, self.BLOCK, self.sigma.shape[0]))
        self.start = np.zeros(num_envs, dtype=np.int64)  # step count of each copy's block's first sample
        self.count = np.zeros(num_envs, dtype=np.int64)  # each copy's instant in its episode (value / advance)
        self._rows = np.arange(num_envs)

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """New streams for copies ``rows``, copy ``rows[j]`` seeded with one draw from ``rngs[j]``."""
        for rng, row in zip(rngs, rows):
            child = np.random.default_rng(int(rng.integers(0, 2**63 - 1)))
            self.rngs[row] = child
            self.block[row] = child.standard_normal(self.block.shape[1:]) * self.sigma
            self.start[row] = 0
            self.count[row] = 0

    def value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The noise (N, n_y) of every copy (of ``rows`` only, if given) at its current instant
        (:class:`uavgym.effects.protocol.Effect`; the instant is the number of :meth:`advance` calls since the
        copy's reset, i.e. its step count)."""
        noise = self.at(self.count)
        return noise if rows is None else noise[rows]

    def advance(self) -> None:
        """Every copy one instant on."""
        self.count += 1

    def at(self, step_count: np.ndarray) -> np.ndarray:
        """The noise (N, n_y) of every copy at instant ``step_count`` (N,) of its episode (counts only grow
        within an episode; a copy's blocks are drawn in order, however far its count has moved)."""
        for row in np.flatnonzero(step_count >= self.start + self.BLOCK):
            while step_count[row] >= self.start[row] + self.BLOCK:
                self.block[row] = self.rngs[row].standard_normal(self.block.shape[1:]) * self.sigma
                self.start[row] += self.BLOCK
        return self.block[self._rows, step_count - self.start]
