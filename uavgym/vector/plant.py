"""The one native vector entry point of every plain uavgym id.

``vector_entry_point="uavgym.vector.plant:<module>.<EnvClass>"`` names the id's single env; this module's
attribute of that name is :class:`uavgym.vector.base.PlantVectorEnv` bound to it
(:func:`uavgym.vector.base.vector_env_class`), so ``gym.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")`` runs N copies of that env as one batch. A third-party plant
registers its own env class the same way:

    register("me/MyPlant-v0", entry_point="me.plant:MyEnv", vector_entry_point="uavgym.vector.plant:me.plant.MyEnv")
"""

from __future__ import annotations

import importlib

from uavgym.vector.base import PlantVectorEnv, vector_env_class


def __getattr__(name: str) -> type[PlantVectorEnv]:
    """The vector env class of the single env ``name`` (``"<module>.<EnvClass>"``)."""
    module, _, cls = name.rpartition(".")
    if not module or name.startswith("__"):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}; name a single env as '<module>.<EnvClass>'")
    single = getattr(importlib.import_module(module), cls, None)
    if single is None:
        raise AttributeError(f"{module!r} has no env class {cls!r}")
    return vector_env_class(single)
