"""Native vector envs: N copies of a uavgym env simulated as one batch (not N Python envs).

- :class:`~uavgym.vector.base.BatchVectorEnv`: the generic ``gymnasium.vector.VectorEnv`` over a plant's
  batch (autoreset modes, per-copy seeding, batched infos);
- :class:`~uavgym.vector.base.PlantVectorEnv`: the vector env of any plant with a single env over a batch
  of one; :mod:`uavgym.vector.plant` is the ``vector_entry_point`` every plain id registers with it;
- :class:`~uavgym.vector.residual.ResidualVectorEnv`: the residual wrapper's semantics on a vector env, with
  one batch-first expert for all copies;
- :class:`uavgym.vector.sb3.SB3VecEnv` (import it from there; it imports stable-baselines3): the adapter
  that stable-baselines3 takes as its ``VecEnv``.

``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` builds them for the registered ids.
"""

from uavgym.vector.base import BatchVectorEnv, PlantVectorEnv, vector_env_class
from uavgym.vector.residual import ResidualVectorEnv, make_residual_vector_env

__all__ = [
    "BatchVectorEnv",
    "PlantVectorEnv",
    "ResidualVectorEnv",
    "make_residual_vector_env",
    "vector_env_class",
]
