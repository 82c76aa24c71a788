"""The optional parts of uavgym and the one-line message a command gives when one is missing.

``pip install uavgym`` installs the core (gymnasium, numpy, scipy, numba): the envs, the experts and
``uavgym evaluate`` of model-based controllers. ``uavgym[rl]`` adds torch, stable-baselines3, TensorBoard,
tqdm, rich and PyYAML, for training and for loading trained models (:mod:`agents`); ``uavgym[plots]`` adds
matplotlib, for ``--plot``; ``uavgym[sweep]`` adds Ray, for ``uavgym sweep`` (:mod:`agents.sweep`).
"""

from __future__ import annotations

import importlib.util
import sys
from typing import Sequence


class MissingExtra(ImportError):
    """An optional dependency is not installed; the message names the extra that installs it."""


def installed(name: str) -> bool:
    """Whether the top-level module ``name`` can be imported, found without importing it (importing torch
    costs 1.5-2 s, which a command that only needs to know costs nothing); a module set to None in
    ``sys.modules`` counts as missing, as Python's import does.

    :param name: an import name, e.g. ``"torch"``
    """
    if name in sys.modules:
        return sys.modules[name] is not None
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def require(extra: str, modules: Sequence[str], purpose: str) -> None:
    """Raise :class:`MissingExtra` unless every module in ``modules`` is :func:`installed` (nothing is imported).

    :param extra: the extra that installs them (``rl``, ``plots``, ``sweep``)
    :param modules: import names, e.g. ``("torch", "stable_baselines3")``
    :param purpose: what needs them, for the message (e.g. ``"training"``)
    """
    for name in modules:
        if not installed(name):
            raise MissingExtra(f"{purpose} needs {name}, which is not installed: pip install 'uavgym[{extra}]'")
