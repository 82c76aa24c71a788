"""The native vector env of ``uavgym/SlungLoad-v0``: N slung-load systems in one ``SlungLoadBatch``.

    envs = gym.make_vec("uavgym/SlungLoad-v0", num_envs=256, vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from uavgym.envs.slung_load import TERMINATION_REASONS, SlungLoadBatch, SlungLoadEnv
from uavgym.vector.base import PlantVectorEnv


class SlungLoadVectorEnv(PlantVectorEnv):
    """``num_envs`` copies of :class:`~uavgym.envs.slung_load.SlungLoadEnv` as one batch (spaces, reward,
    info, episode end: the single env's docstring; autoreset and seeding:
    :class:`~uavgym.vector.base.BatchVectorEnv`). Arguments: :class:`~uavgym.vector.base.PlantVectorEnv`.
    """

    single_env = SlungLoadEnv
    termination_reasons = TERMINATION_REASONS

    @staticmethod
    def make_batch(single: gym.Env, num_envs: int) -> Any:
        return SlungLoadBatch(single.scenario, num_envs, single.batch.reward_weights)
