"""Scenarios: everything a paper experiment fixes, as data (one module per plant).

Every plant's module also has the functions :data:`uavgym.perturbations.PLANT_HOOKS` names, with which
:func:`uavgym.perturbations.perturb` builds a scenario under a held-out perturbation.
"""

from __future__ import annotations

import importlib
import inspect
from typing import Any, Mapping, Sequence, TypeVar

import numpy as np

from uavgym.validation import require_nonnegative

S = TypeVar("S")


def scenario_table(env_id: str) -> tuple[Mapping[str, Any], str]:
    """A plain env id's scenarios by name and the name of its default scenario (the env class of
    ``uavgym.envs.<plant>`` keeps its scenarios in ``uavgym.scenarios.<plant>``).

    :param env_id: a registered plain uavgym env id
    """
    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    env_class = load_env_creator(gym.spec(env_id).entry_point)
    default = inspect.signature(env_class).parameters["scenario"].default
    module = importlib.import_module(env_class.__module__.replace(".envs.", ".scenarios."))
    return module.SCENARIOS, default


def lookup(table: Mapping[str, S], name: str, plant: str) -> S:
    """``table[name]``; or, for a custom scenario, the object ``"module:attribute"`` or ``"file.py:attribute"``
    names, which must be of the table's scenario class; a KeyError lists the scenarios the plant has.

    :param table: the plant's scenarios by name
    :param name: a scenario name or ``module:attribute`` / ``file.py:attribute``
    :param plant: the plant's name, for the message
    """
    if isinstance(name, str) and name not in table and ":" in name:
        from uavgym.control import import_object

        try:
            scenario = import_object(name)
        except ValueError as err:
            raise KeyError(f"custom scenario {name!r} for {plant}: {err}") from None
        kind = type(next(iter(table.values())))
        if not isinstance(scenario, kind):
            raise KeyError(f"custom scenario {name!r} for {plant} is a {type(scenario).__name__}, not a {kind.__name__}")
        return scenario
    if not isinstance(name, str) or name not in table:
        raise KeyError(f"unknown scenario {name!r} for {plant}; available: {', '.join(sorted(table))} "
                       "(or a custom one as module:attribute or file.py:attribute)")
    return table[name]


def draw_scale(rng: np.random.Generator, scale: tuple[float, float], size: int | None = None) -> float | np.ndarray:
    """One factor U(lo, hi) (or ``size`` of them) of a randomisation range, or ``lo`` without a draw when
    lo == hi (a fixed factor, such as a held-out mass perturbation of a scenario that draws none)."""
    lo, hi = scale
    if lo == hi:
        return float(lo) if size is None else np.full(size, float(lo))
    return rng.uniform(lo, hi, size=size) if size is not None else float(rng.uniform(lo, hi))


def check_measurement_noise(value: Sequence[float] | None, outputs: Sequence[str]) -> None:
    """Raise a ValueError unless ``value`` is None or one standard deviation >= 0 per measured output."""
    if value is None:
        return
    if len(value) != len(outputs):
        raise ValueError(
            f"measurement_noise must have one standard deviation per measured output ({', '.join(outputs)}), "
            f"got {value!r}"
        )
    require_nonnegative("measurement_noise", value)
