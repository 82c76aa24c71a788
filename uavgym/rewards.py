"""Reward weights shared by the tracking envs."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TrackingReward:
    """r = -[ (||e|| / error_scale)^2 + effort * ||u / u_max||^2 / m + saturation * (saturated channels) / m ].

    ``e`` is the tracking error after the step, ``u`` the applied input over the step (m channels), and a
    channel counts as saturated when the command reached its limit. A terminated (diverged) step adds
    ``-termination_penalty``. All weights are our choices, documented on each env.

    :param error_scale: error (output units, e.g. rad) that costs 1 per step
    :param effort: weight of the normalised input energy
    :param saturation: weight of the fraction of channels at their limit
    :param termination_penalty: one-off cost of a diverged episode
    """

    error_scale: float = 0.05
    effort: float = 0.01
    saturation: float = 0.1
    termination_penalty: float = 100.0

    def __post_init__(self) -> None:
        if not self.error_scale > 0:
            raise ValueError(f"error_scale must be > 0, got {self.error_scale!r}")
        for name in ("effort", "saturation", "termination_penalty"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
