"""Angle utilities shared by the plants, the experts and the metrics."""

from __future__ import annotations

import numpy as np


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped onto [-pi, pi): ``(a + pi) mod 2 pi - pi`` (floor modulo, so -pi maps to -pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi
