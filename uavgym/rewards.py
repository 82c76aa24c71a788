"""Reward weights shared by the tracking envs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgym.validation import require_nonnegative, require_positive


ERROR_SHAPES = ("quadratic", "log")


@dataclass(frozen=True)
class TrackingReward:
    """r = -[ c(e) + effort * ||u / u_max||^2 / m + saturation * (saturated channels) / m ].

    The error cost is ``c(e) = (||e|| / error_scale)^2`` (``error_shape="quadratic"``, the default) or
    ``c(e) = log(1 + (||e|| / error_scale)^2)`` (``"log"``): the log form grows slowly for large errors, so a
    learner is not dominated by the initial transient and still sees the small steady-state errors.

    ``e`` is the tracking error after the step, ``u`` the applied input over the step (m channels), and a
    channel counts as saturated when the command reached its limit. A terminated (diverged) step adds
    ``-termination_penalty``. All weights are our choices, documented on each env.

    :param error_scale: error (output units, e.g. rad) that costs 1 per step
    :param effort: weight of the normalised input energy
    :param saturation: weight of the fraction of channels at their limit
    :param termination_penalty: one-off cost of a diverged episode
    :param error_shape: ``"quadratic"`` or ``"log"``
    """

    error_scale: float = 0.05
    effort: float = 0.01
    saturation: float = 0.1
    termination_penalty: float = 100.0
    error_shape: str = "quadratic"

    def __post_init__(self) -> None:
        require_positive("error_scale", self.error_scale)
        if self.error_shape not in ERROR_SHAPES:
            raise ValueError(f"error_shape must be one of {ERROR_SHAPES}, got {self.error_shape!r}")
        for name in ("effort", "saturation", "termination_penalty"):
            require_nonnegative(name, getattr(self, name))

    def error_cost(self, error: np.ndarray) -> np.ndarray:
        """c(e) per copy for errors of shape (N, m)."""
        q = np.sum(error**2, axis=1) / self.error_scale**2
        return np.log1p(q) if self.error_shape == "log" else q
