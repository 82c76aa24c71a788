"""uavgym: Gymnasium environments for UAV flight control with published controllers as experts.

``import uavgym`` registers every env id with Gymnasium and imports neither torch nor stable-baselines3.

Env ids:

- ``uavgym/QuadrotorAttitude-v0``: quadrotor attitude under torque saturation (paper 000)
- ``uavgym/QuadrotorAttitude-Residual-v0``: the same with the paper's controller in the loop; the agent's
  action is a bounded correction of its torque
- ``uavgym/QuadrotorTrajectory-v0``: quadrotor 6-DOF trajectory tracking under lumped disturbances (paper 003)
- ``uavgym/QuadrotorTrajectory-Residual-v0``: the same with the NPBSSM expert in the loop; the agent's
  action is a bounded correction of its rotor thrusts
"""

from gymnasium.envs.registration import register, registry

# No id is registered with ``max_episode_steps``: every env truncates itself at its scenario's duration
# (2000 steps for the built-in attitude scenarios), so a longer custom scenario is not cut short.

__version__ = "0.1.0"


def _register(id: str, **kwargs) -> None:
    if id not in registry:
        register(id=id, **kwargs)


_register(
    "uavgym/QuadrotorAttitude-v0",
    entry_point="uavgym.envs.quadrotor_attitude:QuadrotorAttitudeEnv",
    vector_entry_point="uavgym.vector.quadrotor_attitude:QuadrotorAttitudeVectorEnv",
)

_register(
    "uavgym/QuadrotorAttitude-Residual-v0",
    entry_point="uavgym.wrappers.residual:make_residual_env",
    vector_entry_point="uavgym.vector.residual:make_residual_vector_env",
    kwargs={
        "env_id": "uavgym/QuadrotorAttitude-v0",
        "expert": "baselines.quadrotor_attitude:FiniteTimeBackstepping",
    },
)

_register(
    "uavgym/QuadrotorTrajectory-v0",
    entry_point="uavgym.envs.quadrotor_6dof:QuadrotorTrajectoryEnv",
    vector_entry_point="uavgym.vector.quadrotor_6dof:QuadrotorTrajectoryVectorEnv",
)

_register(
    "uavgym/QuadrotorTrajectory-Residual-v0",
    entry_point="uavgym.wrappers.residual:make_residual_env",
    vector_entry_point="uavgym.vector.residual:make_residual_vector_env",
    kwargs={
        "env_id": "uavgym/QuadrotorTrajectory-v0",
        "expert": "baselines.quadrotor_6dof:NPBSSM",
    },
)

# ``uavgym/QuadrotorDelay-v0``: quadrotor (or one axis) with input/measurement delays (paper 002); the
# residual variant runs the paper's predictor + UDE as its expert.
_register(
    "uavgym/QuadrotorDelay-v0",
    entry_point="uavgym.envs.quadrotor_delay:QuadrotorDelayEnv",
    vector_entry_point="uavgym.vector.quadrotor_delay:QuadrotorDelayVectorEnv",
)

_register(
    "uavgym/QuadrotorDelay-Residual-v0",
    entry_point="uavgym.wrappers.residual:make_residual_env",
    vector_entry_point="uavgym.vector.residual:make_residual_vector_env",
    kwargs={
        "env_id": "uavgym/QuadrotorDelay-v0",
        "expert": "baselines.quadrotor_delay:PredictorUDE",
    },
)
