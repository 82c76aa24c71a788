"""The native vector env of ``uavgym/QuadrotorDelay-v0``: N delayed plants in one ``DelayBatch``.

    envs = gym.make_vec("uavgym/QuadrotorDelay-v0", num_envs=256, vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from uavgym.envs.quadrotor_delay import TERMINATION_REASONS, DelayBatch, QuadrotorDelayEnv
from uavgym.vector.base import PlantVectorEnv


class QuadrotorDelayVectorEnv(PlantVectorEnv):
    """``num_envs`` copies of :class:`~uavgym.envs.quadrotor_delay.QuadrotorDelayEnv` as one batch
    (spaces, reward, info, episode end: the single env's docstring; autoreset and seeding:
    :class:`~uavgym.vector.base.BatchVectorEnv`). Arguments: :class:`~uavgym.vector.base.PlantVectorEnv`.
    """

    single_env = QuadrotorDelayEnv
    termination_reasons = TERMINATION_REASONS

    @staticmethod
    def make_batch(single: gym.Env, num_envs: int) -> Any:
        return DelayBatch(single.scenario, num_envs, single.batch.reward_weights)
