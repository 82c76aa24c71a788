"""Input checks shared by plants, scenarios and envs: each raises a ValueError naming the value and the rule."""

from __future__ import annotations

from typing import Iterable

import numpy as np


def require_positive(name: str, value: float | Iterable[float]) -> None:
    """Raise unless every entry of ``value`` is a finite number > 0."""
    arr = np.asarray(value, dtype=float)
    if arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")


def require_nonnegative(name: str, value: float | Iterable[float]) -> None:
    """Raise unless every entry of ``value`` is a finite number >= 0."""
    arr = np.asarray(value, dtype=float)
    if arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{name} must be finite and >= 0, got {value!r}")


def require_scale_range(name: str, value: tuple[float, float], low: float | None = 0.0, strict: bool = False) -> None:
    """Raise unless ``value`` is a finite randomisation range (lo, hi) with lo <= hi and lo >= ``low``
    (lo > ``low`` when ``strict``). Factors on disturbances: ``low = 0``; factors on a physical parameter
    (a mass, a gain): ``strict=True``; None allows any lo (a signed slope)."""
    lo, hi = value
    above = low is None or (lo > low if strict else lo >= low)
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi and above):
        bound = "" if low is None else f" and lo {'>' if strict else '>='} {low:g}"
        raise ValueError(f"{name} must be (lo, hi) with lo <= hi{bound}, got {tuple(value)!r}")


def check_action(action: object, shape: tuple[int, ...]) -> np.ndarray:
    """Return ``action`` as a float array of ``shape`` with entries in [-1, 1], or raise a clear error."""
    if type(action) is np.ndarray and action.shape == shape and action.dtype.kind == "f":  # the usual case
        a = action.astype(np.float64)
        if (np.abs(a) <= 1.0 + 1e-6).all():  # False for NaN and inf, which the checks below reject
            return np.minimum(np.maximum(a, -1.0), 1.0)
    arr = np.asarray(action)
    if arr.dtype.kind not in "fiu":
        raise TypeError(f"action must be a numeric array, got dtype {arr.dtype} ({action!r})")
    if arr.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {arr.shape}")
    arr = arr.astype(np.float64)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"action must be finite, got {arr.tolist()}")
    if np.any(np.abs(arr) > 1.0 + 1e-6):
        raise ValueError(f"action must lie in [-1, 1] (normalised), got {arr.tolist()}")
    return np.clip(arr, -1.0, 1.0)
