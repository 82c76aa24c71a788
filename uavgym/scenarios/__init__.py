"""Scenarios: everything a paper experiment fixes, as data (one module per plant)."""

from __future__ import annotations

from typing import Mapping, TypeVar

S = TypeVar("S")


def lookup(table: Mapping[str, S], name: str, plant: str) -> S:
    """``table[name]``, or a KeyError that lists the scenarios the plant has."""
    if not isinstance(name, str) or name not in table:
        raise KeyError(f"unknown scenario {name!r} for {plant}; available: {', '.join(sorted(table))}")
    return table[name]
