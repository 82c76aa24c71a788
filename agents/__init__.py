"""Reinforcement learning on top of the experts: residual SAC/TD3/PPO via stable-baselines3, pure RL for contrast.

- :mod:`agents.config`: the run configuration saved beside every model (``config.json``)
- :mod:`agents.algorithms`: the algorithms by name
- :mod:`agents.hyperparameters`: the hyperparameters per env id, read from ``agents/hyperparams/<algo>.yml``
- :mod:`agents.monitor`: the paper metrics on held-out seeds, logged to TensorBoard while a run trains
- :mod:`agents.checkpoints`: the SHA-256 manifest of the checkpoints a resume trusts
- :mod:`agents.training`: build the training env from a config, train with checkpoints, resume
- :mod:`agents.actor`: a trained policy's deterministic action in numpy, from the tensors of ``model.zip``
- :mod:`agents.controller`: a trained run loaded back (weights only) as a :class:`uavgym.control.Controller`
- :mod:`agents.policy`: a trained run as an SB3 policy (weights only), for inspection
- :mod:`agents.cli`: ``uavgym train`` (and ``python train.py``)

Needs the ``rl`` extra (``pip install 'uavgym[rl]'``): without torch, stable-baselines3 or PyYAML,
``import agents`` raises :class:`uavgym.extras.MissingExtra`, whose one line says so. Loading and evaluating
a trained run imports neither torch nor stable-baselines3 (:mod:`agents.controller`).
"""

from uavgym.extras import require

require("rl", ("torch", "stable_baselines3", "yaml"), "training and loading trained models")

from agents.config import RunConfig  # noqa: E402  (after the check, so a missing extra gets its message)
from agents.controller import TrainedController, load  # noqa: E402

__all__ = ["RunConfig", "TrainedController", "load"]
