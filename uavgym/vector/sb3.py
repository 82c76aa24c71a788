"""The adapter that lets stable-baselines3 train on a native vector env (this module imports SB3).

    from stable_baselines3.common.vec_env import VecMonitor
    venv = gym.make_vec("uavgym/QuadrotorAttitude-v0", num_envs=8, vectorization_mode="vector_entry_point",
                        autoreset_mode="SameStep")
    model = SAC("MlpPolicy", VecMonitor(SB3VecEnv(venv)))

SB3's ``VecEnv`` contract, as :class:`stable_baselines3.common.vec_env.DummyVecEnv` meets it: ``step_wait``
returns ``(obs, rewards, dones, infos)`` with ``dones = terminated | truncated`` and one info dict per copy;
a copy that is done has already been reset (the returned observation is the new episode's first), its info
is the ended episode's last info plus ``terminal_observation`` (the last observation) and
``TimeLimit.truncated`` (truncated and not terminated); the reset info goes to ``reset_infos``. ``seed(s)``
seeds copy ``i`` with ``s + i`` at the next ``reset()``. A native vector env in ``SameStep`` autoreset mode
gives exactly that, so copy ``i`` here is ``DummyVecEnv``'s env ``i`` bit for bit.
"""

from __future__ import annotations

from typing import Any, Iterable, Sequence

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from uavgym.vector.base import BatchVectorEnv


def _copy_infos(infos: dict[str, Any], num_envs: int) -> list[dict[str, Any]]:
    """A gymnasium vector info as one dict per copy (scalars as Python numbers, as the single env gives them;
    an array entry's row ``i`` as copy ``i``'s array, a view of one copy of the vector's array, so a copy's
    info stays as it was when later steps reuse the vector env's buffers)."""
    keys, columns, partial = [], [], []
    for key, value in infos.items():
        if key.startswith("_") or key in ("final_obs", "final_info"):
            continue
        if value.ndim == 1 and value.dtype != object:
            items = value.tolist()  # Python floats and bools, like ndarray.item()
        else:
            items = list(value if value.ndim == 1 else value.copy())
        present = infos[f"_{key}"]
        if present.all():
            keys.append(key)
            columns.append(items)
        else:
            partial.append((key, items, np.flatnonzero(present)))
    out = [dict(zip(keys, row)) for row in zip(*columns)] if keys else [{} for _ in range(num_envs)]
    for key, items, rows in partial:
        for i in rows:
            out[i][key] = items[i]
    return out


class SB3VecEnv(VecEnv):
    """A native uavgym vector env (``SameStep`` autoreset) as stable-baselines3's ``VecEnv``.

    Observations and rewards are float32 (as DummyVecEnv gives them). ``get_attr``/``env_method`` reach the
    vector env itself (one object for all copies), so they return the same value for every index.

    :param venv: a :class:`~uavgym.vector.base.BatchVectorEnv` (plain or residual) with
        ``autoreset_mode="SameStep"``
    """

    def __init__(self, venv: BatchVectorEnv) -> None:
        if not isinstance(venv, BatchVectorEnv):
            raise TypeError(f"venv must be a uavgym native vector env (BatchVectorEnv), got {type(venv).__name__}")
        if venv.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError(
                f"SB3 resets done envs within the same step: build the vector env with autoreset_mode='SameStep' "
                f"(got {venv.autoreset_mode.value})"
            )
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> VecEnvObs:
        seeds = self._seeds
        if any(s is not None for s in seeds):
            obs, infos = self.venv.reset(seed=list(seeds))
        else:
            obs, infos = self.venv.reset()
        if any(self._options):
            raise ValueError(f"this VecEnv takes no reset options, got {self._options}")
        self.reset_infos = _copy_infos(infos, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        out = _copy_infos(infos, self.num_envs)
        if dones.any():
            final = _copy_infos(infos["final_info"], self.num_envs)
            for i in np.flatnonzero(dones):
                self.reset_infos[i] = out[i]  # a done copy's top-level info is its reset info
                out[i] = final[i]
                out[i]["terminal_observation"] = infos["final_obs"][i]
        for i, info in enumerate(out):
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.venv.close()

    def _indices(self, indices: VecEnvIndices) -> Iterable[int]:
        return self._get_indices(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]
