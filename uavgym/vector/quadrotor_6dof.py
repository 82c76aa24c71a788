"""The native vector env of ``uavgym/QuadrotorTrajectory-v0``: N 6-DOF quadrotors in one ``TrajectoryBatch``.

    envs = gym.make_vec("uavgym/QuadrotorTrajectory-v0", num_envs=1024, vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

from uavgym.envs.quadrotor_6dof import TERMINATION_REASONS, QuadrotorTrajectoryEnv
from uavgym.vector.base import PlantVectorEnv


class QuadrotorTrajectoryVectorEnv(PlantVectorEnv):
    """``num_envs`` copies of :class:`~uavgym.envs.quadrotor_6dof.QuadrotorTrajectoryEnv` as one batch
    (spaces, reward, info, episode end: the single env's docstring; autoreset and seeding:
    :class:`~uavgym.vector.base.BatchVectorEnv`). Arguments: :class:`~uavgym.vector.base.PlantVectorEnv`.
    """

    single_env = QuadrotorTrajectoryEnv
    termination_reasons = TERMINATION_REASONS
