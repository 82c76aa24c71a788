"""Controller names of a command line resolved to factories, and the labels their table rows get.

A name is an expert of the env (:data:`baselines.EXPERTS`), a training run directory (loaded through
:func:`agents.controller.controller_factory`, so ``agents`` and torch are imported only then), or a custom
controller as ``module:Class`` or ``file.py:Class`` (a factory ``(spec, num_envs) -> Controller``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Collection, Sequence

from baselines import EXPERTS, base_env_id, controller_names
from uavgym.control import ControllerFactory, resolve


def resolve_controllers(env_id: str, names: Sequence[str]) -> dict[str, ControllerFactory]:
    """Turn command-line names into factories, keyed by their labels (:func:`controller_labels`). A
    ValueError names an unknown controller, a missing run directory, a run of another env or a controller
    given twice.

    :param env_id: the plain env id
    :param names: what the command line gave
    """
    table = EXPERTS.get(base_env_id(env_id), {})
    factories: list[ControllerFactory] = []
    for name in names:
        if name in table:
            factories.append(resolve(table[name]))
        elif Path(name).is_dir():
            from agents.config import RunConfig
            from agents.controller import controller_factory

            trained_on = RunConfig.load(name).env_id
            if trained_on != base_env_id(env_id):
                raise ValueError(f"run directory {name!r} was trained on {trained_on}, not on {env_id} (choose it with --env)")
            factories.append(controller_factory(name))
        elif ":" in name:
            factory = resolve(name)
            if not callable(factory):
                raise ValueError(f"custom controller {name!r} is not a class or factory (spec, num_envs) -> Controller")
            factories.append(factory)
        elif _looks_like_path(name):
            raise ValueError(f"run directory {name!r} does not exist")
        else:
            raise ValueError(
                f"unknown controller {name!r}: not an expert of {env_id} ({', '.join(controller_names(env_id))}), "
                "not a training run directory and not a custom module:Class"
            )
    return dict(zip(controller_labels(names, table), factories))


def controller_labels(names: Sequence[str], experts: Collection[str] = ()) -> list[str]:
    """One distinct table label per controller of the command line: an expert's name; a run directory's
    shortest trailing path that no other controller's label shares (``runs/a/tiny`` and ``runs/b/tiny``
    become ``a/tiny`` and ``b/tiny``; a lone ``runs/a/tiny`` is ``tiny``); a custom ``module:Class``'s class
    name, or the whole target where that is taken. A ValueError names a controller given twice.

    :param names: what the command line gave
    :param experts: the env's expert names (the other names are run directories or custom targets)
    """
    keys: list[str] = []
    candidates: list[list[str]] = []  # each controller's possible labels, shortest first
    for name in names:
        if name in experts:
            key, options = name, [name]
        elif ":" in name:
            key, options = name, [name.rsplit(":", 1)[1], name]
        else:
            path = Path(name).expanduser().resolve()
            key = str(path)
            options = [Path(*path.parts[-depth:]).as_posix() for depth in range(1, len(path.parts) + 1)]
        if key in keys:
            raise ValueError(f"controller {name!r} is given twice")
        keys.append(key)
        candidates.append(options)
    level = [0] * len(names)
    while True:
        labels = [options[k] for options, k in zip(candidates, level)]
        clashing = [i for i, label in enumerate(labels) if labels.count(label) > 1]
        if not clashing:
            return labels
        longer = [i for i in clashing if level[i] + 1 < len(candidates[i])]
        if not longer:
            a, b = clashing[:2]
            raise ValueError(f"controllers {names[a]!r} and {names[b]!r} would both be labelled {labels[a]!r}")
        for i in longer:
            level[i] += 1


def _looks_like_path(name: str) -> bool:
    """Whether a controller name was meant as a directory (it has a path separator or starts with . or ~)."""
    return "/" in name or "\\" in name or name.startswith((".", "~"))
