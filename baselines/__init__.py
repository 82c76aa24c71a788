"""Model-based observers and controllers: each paper's expert and the controllers it is compared with.

Every controller follows :class:`uavgym.control.Controller` and is built as ``Cls(spec, num_envs)`` from the
env's :class:`uavgym.control.ControlSpec`. :data:`EXPERTS` names them per env id, for the CLI, the evaluator
and ``train.py``.
"""

from __future__ import annotations

from uavgym.control import Controller, ControlSpec, resolve
from uavgym.manifest import PLANTS

EXPERTS: dict[str, dict[str, str]] = {plant.env_id: dict(plant.experts) for plant in PLANTS}
"""Per env id: controller name -> ``"module:Class"`` (from :data:`uavgym.manifest.PLANTS`). ``"paper"`` is always
the paper's expert."""


def base_env_id(env_id: str) -> str:
    """The plain env id behind a residual id (``...-Residual-v0`` -> ``...-v0``)."""
    return env_id.replace("-Residual-", "-")


def controller_names(env_id: str) -> list[str]:
    """Names of the model-based controllers available for ``env_id``."""
    return list(EXPERTS.get(base_env_id(env_id), {}))


def make_controller(env_id: str, name: str, spec: ControlSpec, num_envs: int = 1) -> Controller:
    """Build the controller ``name`` (e.g. ``"paper"``, ``"literature"``, ``"pid"``) for ``env_id``."""
    table = EXPERTS.get(base_env_id(env_id))
    if table is None:
        raise KeyError(f"no model-based controllers registered for {env_id!r}; known envs: {', '.join(EXPERTS)}")
    if name not in table:
        raise KeyError(f"unknown controller {name!r} for {env_id}; available: {', '.join(table)}")
    return resolve(table[name])(spec, num_envs)
