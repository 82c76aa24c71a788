"""The native vector env of ``uavgym/FixedWingAttitude-v0``: N aircraft in one ``FixedWingBatch``.

    envs = gym.make_vec("uavgym/FixedWingAttitude-v0", num_envs=256, vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from uavgym.envs.fixed_wing import TERMINATION_REASONS, FixedWingAttitudeEnv, FixedWingBatch
from uavgym.vector.base import PlantVectorEnv


class FixedWingAttitudeVectorEnv(PlantVectorEnv):
    """``num_envs`` copies of :class:`~uavgym.envs.fixed_wing.FixedWingAttitudeEnv` as one batch (spaces,
    reward, info, episode end: the single env's docstring; autoreset and seeding:
    :class:`~uavgym.vector.base.BatchVectorEnv`). Arguments: :class:`~uavgym.vector.base.PlantVectorEnv`.
    """

    single_env = FixedWingAttitudeEnv
    termination_reasons = TERMINATION_REASONS

    @staticmethod
    def make_batch(single: gym.Env, num_envs: int) -> Any:
        return FixedWingBatch(single.scenario, num_envs, single.batch.reward_weights)
