"""uavgym: Gymnasium environments for UAV flight control with published controllers as experts.

``import uavgym`` registers every env id with Gymnasium and imports neither torch nor stable-baselines3.

Env ids:

- ``uavgym/QuadrotorAttitude-v0``: quadrotor attitude under torque saturation (paper 000)
- ``uavgym/QuadrotorAttitude-Residual-v0``: the same with the paper's controller in the loop; the agent's
  action is a bounded correction of its torque
- ``uavgym/QuadrotorTrajectory-v0``: quadrotor 6-DOF trajectory tracking under lumped disturbances (paper 003)
- ``uavgym/QuadrotorTrajectory-Residual-v0``: the same with the NPBSSM expert in the loop; the agent's
  action is a bounded correction of its rotor thrusts
- ``uavgym/QuadrotorDelay-v0``: quadrotor attitude and height (or one axis) with input and measurement delays,
  gusts and load disturbances (paper 002)
- ``uavgym/QuadrotorDelay-Residual-v0``: the same with the paper's predictor + UDE in the loop; the agent's
  action is a bounded correction of its inputs
- ``uavgym/FixedWingAttitude-v0``: fixed-wing attitude under gusts, sensor faults and input/output
  saturation (paper 001)
- ``uavgym/FixedWingAttitude-Residual-v0``: the same with the paper's observer-based backstepping in the loop
- ``uavgym/SlungLoad-v0``: quadrotor slung-load transport with a force-vector input and anti-swing (paper 004)
- ``uavgym/SlungLoad-Residual-v0``: the same with the CFO + finite-time energy anti-swing expert in the loop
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
    vector_entry_point="uavgym.vector.plant:uavgym.envs.quadrotor_attitude.QuadrotorAttitudeEnv",
)

_register(
    "uavgym/QuadrotorAttitude-Residual-v0",
    entry_point="uavgym.wrappers.residual:ResidualEnv",
    vector_entry_point="uavgym.vector.residual:make_residual_vector_env",
    kwargs={
        "env_id": "uavgym/QuadrotorAttitude-v0",
        "expert": "baselines.quadrotor_attitude:FiniteTimeBackstepping",
    },
)

_register(
    "uavgym/QuadrotorTrajectory-v0",
    entry_point="uavgym.envs.quadrotor_6dof:QuadrotorTrajectoryEnv",
    vector_entry_point="uavgym.vector.plant:uavgym.envs.quadrotor_6dof.QuadrotorTrajectoryEnv",
)

_register(
    "uavgym/QuadrotorTrajectory-Residual-v0",
    entry_point="uavgym.wrappers.residual:ResidualEnv",
    vector_entry_point="uavgym.vector.residual:make_residual_vector_env",
    kwargs={
        "env_id": "uavgym/QuadrotorTrajectory-v0",
        "expert": "baselines.quadrotor_6dof.npbssm:NPBSSM",
    },
)

# ``uavgym/QuadrotorDelay-v0``: quadrotor (or one axis) with input/measurement delays (paper 002); the
# residual variant runs the paper's predictor + UDE as its expert.
_register(
    "uavgym/QuadrotorDelay-v0",
    entry_point="uavgym.envs.quadrotor_delay:QuadrotorDelayEnv",
    vector_entry_point="uavgym.vector.plant:uavgym.envs.quadrotor_delay.QuadrotorDelayEnv",
)

_register(
    "uavgym/QuadrotorDelay-Residual-v0",
    entry_point="uavgym.wrappers.residual:ResidualEnv",
    vector_entry_point="uavgym.vector.residual:make_residual_vector_env",
    kwargs={
        "env_id": "uavgym/QuadrotorDelay-v0",
        "expert": "baselines.quadrotor_delay:PredictorUDE",
    },
)

# ``uavgym/SlungLoad-v0``: quadrotor slung-load system, position loop with the force U1 (paper 004); the
# residual variant runs the paper's CFO + finite-time energy-based anti-swing controller as its expert.
_register(
    "uavgym/SlungLoad-v0",
    entry_point="uavgym.envs.slung_load:SlungLoadEnv",
    vector_entry_point="uavgym.vector.plant:uavgym.envs.slung_load.SlungLoadEnv",
)

_register(
    "uavgym/SlungLoad-Residual-v0",
    entry_point="uavgym.wrappers.residual:ResidualEnv",
    vector_entry_point="uavgym.vector.residual:make_residual_vector_env",
    kwargs={
        "env_id": "uavgym/SlungLoad-v0",
        "expert": "baselines.slung_load:CFOAntiSwing",
    },
)

# ``uavgym/FixedWingAttitude-v0``: fixed-wing attitude under gusts, sensor faults and I/O saturation (paper
# 001); the residual variant runs the paper's observer-based anti-saturation backstepping as its expert.
_register(
    "uavgym/FixedWingAttitude-v0",
    entry_point="uavgym.envs.fixed_wing:FixedWingAttitudeEnv",
    vector_entry_point="uavgym.vector.fixed_wing:FixedWingAttitudeVectorEnv",
)

_register(
    "uavgym/FixedWingAttitude-Residual-v0",
    entry_point="uavgym.wrappers.residual:ResidualEnv",
    vector_entry_point="uavgym.vector.residual:make_residual_vector_env",
    kwargs={
        "env_id": "uavgym/FixedWingAttitude-v0",
        "expert": "baselines.fixed_wing:ObserverBackstepping",
    },
)
