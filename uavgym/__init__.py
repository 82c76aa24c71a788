"""uavgym: Gymnasium environments for UAV flight control with published controllers as experts.

``import uavgym`` registers every env id with Gymnasium and imports neither torch nor stable-baselines3.

Env ids:

- ``uavgym/QuadrotorAttitude-v0``: quadrotor attitude under torque saturation (paper 000)
- ``uavgym/QuadrotorAttitude-Residual-v0``: the same with the paper's controller in the loop; the agent's
  action is a bounded correction of its torque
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
)

_register(
    "uavgym/QuadrotorAttitude-Residual-v0",
    entry_point="uavgym.wrappers.residual:make_residual_env",
    kwargs={
        "env_id": "uavgym/QuadrotorAttitude-v0",
        "expert": "baselines.quadrotor_attitude:FiniteTimeBackstepping",
    },
)
