"""Reinforcement learning on top of the experts: residual SAC/TD3/PPO via stable-baselines3, pure RL for contrast.

- :mod:`agents.config`: the run configuration saved beside every model (``config.json``)
- :mod:`agents.algorithms`: the algorithms and their hyperparameters, in one place
- :mod:`agents.training`: build the training env from a config, train with checkpoints, resume
- :mod:`agents.policy`: a trained model loaded back as a :class:`uavgym.control.Controller`
"""

from agents.config import RunConfig
from agents.policy import TrainedController, load

__all__ = ["RunConfig", "TrainedController", "load"]
