"""Wrappers around uavgym envs."""

from uavgym.wrappers.residual import ResidualWrapper, make_residual_env

__all__ = ["ResidualWrapper", "make_residual_env"]
