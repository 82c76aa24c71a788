"""Symmetric saturation, the one used for actuators and for saturated virtual control laws alike.

sat(u_i) = u_bar sign(u_i) if |u_i| >= u_bar, else u_i   (paper 000, Sec. "System Description").
"""

from __future__ import annotations

import numpy as np


def saturate(u: np.ndarray, limit: np.ndarray | float) -> np.ndarray:
    """Clip ``u`` elementwise to ``[-limit, limit]``; ``limit`` broadcasts against ``u`` and must be > 0."""
    if not (isinstance(limit, (int, float)) and limit > 0):  # the common scalar case needs no array check
        limit = np.asarray(limit, dtype=float)
        if np.any(~(limit > 0)):
            raise ValueError(f"saturation limit must be positive, got {limit!r}")
    return np.minimum(np.maximum(u, -limit), limit)


def saturated(u: np.ndarray, limit: np.ndarray | float) -> np.ndarray:
    """Boolean mask of the entries of ``u`` that the saturation clips (|u_i| >= limit)."""
    return np.abs(u) >= np.asarray(limit, dtype=float)


def saturate_about(u: np.ndarray, center: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The saturation for an input range [center - half, center + half] that is not symmetric about zero
    (thrusts, forces with gravity trim): ``center + saturate(u - center, half)``, and the mask of the entries
    it clips."""
    deviation = u - center
    return center + saturate(deviation, half), saturated(deviation, half)
