"""The native vector env of ``uavgym/QuadrotorAttitude-v0``: N attitude plants in one :class:`AttitudeBatch`.

    envs = gym.make_vec("uavgym/QuadrotorAttitude-v0", num_envs=4096, vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

from typing import Any

from gymnasium.vector import AutoresetMode

from uavgym.envs.quadrotor_attitude import TERMINATION_REASONS, QuadrotorAttitudeEnv
from uavgym.vector.base import PlantVectorEnv


class QuadrotorAttitudeVectorEnv(PlantVectorEnv):
    """``num_envs`` copies of :class:`~uavgym.envs.quadrotor_attitude.QuadrotorAttitudeEnv` stepped as one
    :class:`~uavgym.envs.quadrotor_attitude.AttitudeBatch` (spaces, reward, info and episode end: the single
    env's docstring; autoreset and seeding: :class:`~uavgym.vector.base.BatchVectorEnv`).

    Autoreset: ``NextStep`` by default (gymnasium's default); ``SameStep`` and ``Disabled`` on request.
    Seeding: ``reset(seed=s)`` makes copy ``i`` the single env after ``reset(seed=s + i)``, bit for bit.

    :param num_envs: number of copies N
    :param scenario: a scenario name or an :class:`~uavgym.scenarios.quadrotor_attitude.AttitudeScenario`
        (one scenario for all copies; randomised scenarios draw each copy's parameters from its own generator)
    :param params: plant parameters (the single env's default)
    :param reward: reward weights (the single env's default)
    :param autoreset_mode: ``"NextStep"``, ``"SameStep"`` or ``"Disabled"``
    :param max_episode_steps: optional extra truncation (the env truncates itself at the scenario's duration)
    :param threads: threads the compiled step may use for large N (``N / threads >= 1024``); the results
        do not depend on it
    """

    single_env = QuadrotorAttitudeEnv
    termination_reasons = TERMINATION_REASONS

    def __init__(
        self,
        num_envs: int = 1,
        scenario: Any = "paper",
        params: Any = None,
        reward: Any = None,
        render_mode: str | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        threads: int = 1,
    ) -> None:
        if not (isinstance(threads, int) and threads >= 1):
            raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
        super().__init__(
            num_envs,
            autoreset_mode=autoreset_mode,
            max_episode_steps=max_episode_steps,
            scenario=scenario,
            params=params,
            reward=reward,
            render_mode=render_mode,
        )
        self.batch.threads = threads
