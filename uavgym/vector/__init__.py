"""Native vector envs: N copies of a uavgym env simulated as one batch (not N Python envs).

- :class:`~uavgym.vector.base.BatchVectorEnv`: the generic ``gymnasium.vector.VectorEnv`` over a plant's
  batch (autoreset modes, per-copy seeding, batched infos); a plant's vector env is a small subclass;
- :class:`~uavgym.vector.base.PlantVectorEnv`: that subclass for a plant with a single env over a batch of one;
- :class:`~uavgym.vector.quadrotor_attitude.QuadrotorAttitudeVectorEnv`: ``uavgym/QuadrotorAttitude-v0``;
- :class:`~uavgym.vector.quadrotor_6dof.QuadrotorTrajectoryVectorEnv`: ``uavgym/QuadrotorTrajectory-v0``;
- :class:`~uavgym.vector.quadrotor_delay.QuadrotorDelayVectorEnv`: ``uavgym/QuadrotorDelay-v0``;
- :class:`~uavgym.vector.slung_load.SlungLoadVectorEnv`: ``uavgym/SlungLoad-v0``;
- :class:`~uavgym.vector.fixed_wing.FixedWingAttitudeVectorEnv`: ``uavgym/FixedWingAttitude-v0``;
- :class:`~uavgym.vector.residual.ResidualVectorEnv`: the residual wrapper's semantics on a vector env, with
  one batch-first expert for all copies;
- :class:`uavgym.vector.sb3.SB3VecEnv` (import it from there; it imports stable-baselines3): the adapter
  that stable-baselines3 takes as its ``VecEnv``.

``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` builds them for the registered ids.
"""

from uavgym.vector.base import BatchVectorEnv, PlantVectorEnv
from uavgym.vector.fixed_wing import FixedWingAttitudeVectorEnv
from uavgym.vector.quadrotor_6dof import QuadrotorTrajectoryVectorEnv
from uavgym.vector.quadrotor_attitude import QuadrotorAttitudeVectorEnv
from uavgym.vector.quadrotor_delay import QuadrotorDelayVectorEnv
from uavgym.vector.residual import ResidualVectorEnv, make_residual_vector_env
from uavgym.vector.slung_load import SlungLoadVectorEnv

__all__ = [
    "BatchVectorEnv",
    "FixedWingAttitudeVectorEnv",
    "PlantVectorEnv",
    "QuadrotorAttitudeVectorEnv",
    "QuadrotorDelayVectorEnv",
    "QuadrotorTrajectoryVectorEnv",
    "ResidualVectorEnv",
    "SlungLoadVectorEnv",
    "make_residual_vector_env",
]
