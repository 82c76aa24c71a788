"""The RL algorithms and every hyperparameter that differs from stable-baselines3's defaults, in one place."""

from __future__ import annotations

from typing import Any

from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm

ALGORITHMS: dict[str, type[BaseAlgorithm]] = {"sac": SAC, "td3": TD3, "ppo": PPO}

OFF_POLICY = {"sac", "td3"}

_OFF_POLICY_COMMON: dict[str, Any] = dict(
    learning_rate=1e-3,
    buffer_size=200_000,
    learning_starts=1_000,
    batch_size=256,
    gamma=0.98,
    train_freq=2,
    gradient_steps=1,
    policy_kwargs=dict(net_arch=[64, 64]),
)
"""What SAC and TD3 share. Small networks: the residual is a small correction of a good controller, and
2 CPU cores must train it in minutes. Updates every 2 steps, 1 gradient step each, halve the cost per
env step."""

HYPERPARAMETERS: dict[str, dict[str, Any]] = {
    "sac": dict(_OFF_POLICY_COMMON, tau=0.01),
    "td3": dict(_OFF_POLICY_COMMON),
    "ppo": dict(
        learning_rate=3e-4,
        n_steps=2048,
        batch_size=256,
        gamma=0.98,
        policy_kwargs=dict(net_arch=[64, 64]),
    ),
}
