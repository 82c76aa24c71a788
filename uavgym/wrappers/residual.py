"""Residual control: an expert controller runs inside the env and the agent learns a bounded correction.

    u = sat(u_expert + beta * a * u_max),   a in [-1, 1]^m

(Johannink et al., "Residual Reinforcement Learning for Robot Control", ICRA 2019; Silver et al.,
"Residual Policy Learning", 2018.) The expert is reset with the env and sees only the env's measurement;
its (normalised) command is appended to the observation, so the agent knows what it is correcting.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from uavgym.control import Controller, ControllerFactory, resolve
from uavgym.validation import check_action

EXPERT_OBS_CLIP = 2.0
"""The expert's normalised command is clipped to +-2 in the observation (1 = the input limit)."""


class ResidualWrapper(gym.Wrapper):
    """Runs ``expert`` every control period of ``env`` and adds the agent's bounded correction.

    ## Action space
    ``Box(-1, 1, (m,), float32)``: the correction, scaled by ``beta * u_max`` (u_max = the env's upper
    input limit per channel) and added to the expert's physical input before saturation. A zero action
    reproduces the expert exactly.

    ## Observation space
    The wrapped env's observation followed by the expert's command for the current measurement, normalised
    onto the input range (+-1 at the limits) and clipped to +-2: ``n_obs + m`` entries (also on the last
    step of an episode, so a learner bootstraps from a consistent observation).

    ## Stepping
    One agent step lasts ``action_repeat`` control periods: the agent's correction is held while the
    expert acts every period. The reward is the sum over those periods; the episode ends as soon as the
    wrapped env ends. ``info`` is the last period's, plus ``expert_input`` and ``residual_input`` (N m).

    :param env: a uavgym env (it must expose ``unwrapped.measurement`` and ``unwrapped.control_spec``)
    :param expert: a controller, a factory ``(spec, num_envs) -> Controller``, or ``"module:Class"``
    :param beta: authority of the correction as a fraction of the input limit, in (0, 1]
    :param action_repeat: control periods per agent step (k >= 1)
    """

    def __init__(
        self,
        env: gym.Env,
        expert: Controller | ControllerFactory | str,
        beta: float = 0.2,
        action_repeat: int = 1,
    ) -> None:
        super().__init__(env)
        if not (isinstance(beta, (int, float)) and 0 < beta <= 1):
            raise ValueError(f"beta must be a number in (0, 1], got {beta!r}")
        if not (isinstance(action_repeat, (int, np.integer)) and action_repeat >= 1):
            raise ValueError(f"action_repeat must be an integer >= 1, got {action_repeat!r}")
        base = env.unwrapped
        if not hasattr(base, "control_spec"):
            raise TypeError(f"{type(base).__name__} has no control_spec: wrap a uavgym env")
        self.control_spec = base.control_spec
        if isinstance(expert, (str, type)) or (callable(expert) and not hasattr(expert, "act")):
            expert = resolve(expert)(self.control_spec, 1)
        if not isinstance(expert, Controller):
            raise TypeError(f"expert must follow uavgym.control.Controller, got {type(expert).__name__}")
        self.expert = expert
        self.beta = float(beta)
        self.action_repeat = int(action_repeat)
        m = self.control_spec.num_inputs
        self.u_max = np.asarray(self.control_spec.input_high, dtype=float)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(m,), dtype=np.float32)
        inner = env.observation_space
        low = np.concatenate([inner.low, np.full(m, -EXPERT_OBS_CLIP)]).astype(np.float32)
        high = np.concatenate([inner.high, np.full(m, EXPERT_OBS_CLIP)]).astype(np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._expert_input: np.ndarray | None = None

    def _expert_step(self) -> np.ndarray:
        """The expert's input for the current measurement (acts exactly once per control period).

        After a diverged step the measurement may be non-finite; the previous input is kept then, so the
        observation handed to the learner stays finite.
        """
        with np.errstate(all="ignore"):
            u = np.asarray(self.expert.act(self.env.unwrapped.measurement), dtype=float)[0]
        if np.all(np.isfinite(u)) or self._expert_input is None:
            self._expert_input = u
        return self._expert_input

    def _observe(self, obs: np.ndarray) -> np.ndarray:
        u_e = np.clip(self.control_spec.normalize(self._expert_input), -EXPERT_OBS_CLIP, EXPERT_OBS_CLIP)
        return np.concatenate([obs, u_e]).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.expert.reset(seed=seed)
        self._expert_step()
        return self._observe(obs), info

    def step(self, action):
        if self._expert_input is None:
            raise RuntimeError("call reset() before step()")
        a = check_action(action, self.action_space.shape)
        residual = self.beta * a * self.u_max
        total = 0.0
        for _ in range(self.action_repeat):
            expert_input = self._expert_input
            command = np.clip(self.control_spec.normalize(expert_input + residual), -1.0, 1.0).astype(np.float32)
            obs, reward, terminated, truncated, info = self.env.step(command)
            total += float(reward)
            info = dict(info, expert_input=expert_input, residual_input=residual)
            self._expert_step()
            if terminated or truncated:
                break
        return self._observe(obs), total, terminated, truncated, info


def make_residual_env(
    env_id: str,
    expert: Controller | ControllerFactory | str,
    beta: float = 0.2,
    action_repeat: int = 1,
    **env_kwargs: Any,
) -> ResidualWrapper:
    """``gym.make(env_id, **env_kwargs)`` wrapped in :class:`ResidualWrapper` (the registered entry point)."""
    return ResidualWrapper(gym.make(env_id, **env_kwargs), expert=expert, beta=beta, action_repeat=action_repeat)
