"""uavgym: Gymnasium environments for UAV flight control with published controllers as experts.

``import uavgym`` registers every env id with Gymnasium and imports neither torch nor stable-baselines3.

Each plant of :data:`uavgym.manifest.PLANTS` registers two ids: the plain env (e.g.
``uavgym/QuadrotorAttitude-v0``) and its residual id (``uavgym/QuadrotorAttitude-Residual-v0``: the paper's
expert in the loop, the agent's action a bounded correction of its input). ``uavgym list`` prints them with
their scenarios and controllers.
"""

from uavgym.manifest import PLANTS

__version__ = "0.1.0"

for _plant in PLANTS:
    _plant.register()
del _plant
