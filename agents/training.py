"""Build the training env from a :class:`RunConfig`, train with checkpoints, resume, save on Ctrl-C."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from typing import Any

import gymnasium as gym
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import CheckpointCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from agents.algorithms import ALGORITHMS, HYPERPARAMETERS, OFF_POLICY
from agents.config import RunConfig
from agents.policy import MODEL_FILE
from baselines import EXPERTS
from uavgym.wrappers.residual import ResidualWrapper

CHECKPOINT_DIR = "checkpoints"
CHECKPOINT_PREFIX = "model"


def make_env(config: RunConfig, scenario: str | None = None) -> gym.Env:
    """The env a run trains on: the plain env, wrapped in the residual wrapper for residual runs."""
    env = gym.make(config.env_id, scenario=scenario or config.train_scenario)
    overrides = {k: v for k, v in (("error_scale", config.error_scale), ("error_shape", config.error_shape)) if v is not None}
    if overrides:
        reward = dataclasses.replace(env.unwrapped.default_reward, **overrides)
        env = gym.make(config.env_id, scenario=scenario or config.train_scenario, reward=reward)
    if config.residual:
        env = ResidualWrapper(
            env, expert=EXPERTS[config.env_id][config.expert], beta=config.beta, action_repeat=config.action_repeat
        )
    return env


def make_training_vec_env(config: RunConfig) -> VecEnv:
    """``n_envs`` monitored copies of :func:`make_env`'s env for SB3, seeded ``seed, seed + 1, ...``.

    Envs with a native vector env (``vector_entry_point``) run as one batch of ``n_envs`` copies
    (:mod:`uavgym.vector`, SameStep autoreset) behind :class:`uavgym.vector.sb3.SB3VecEnv` and
    ``VecMonitor``: copy ``i`` is bit for bit env ``i`` of ``DummyVecEnv([Monitor(make_env(config)), ...])``
    (the copies take :func:`make_env`'s scenario and reward), with the same episode statistics in
    ``info["episode"]``. Other envs use that DummyVecEnv.
    """
    if gym.spec(config.env_id).vector_entry_point is None:
        vec: VecEnv = DummyVecEnv([lambda: Monitor(make_env(config)) for _ in range(config.n_envs)])
    else:
        from stable_baselines3.common.vec_env import VecMonitor

        from uavgym.vector import make_residual_vector_env
        from uavgym.vector.sb3 import SB3VecEnv

        single = make_env(config).unwrapped  # what every copy is: its scenario and reward
        kwargs = dict(scenario=single.scenario, reward=single.batch.reward_weights, autoreset_mode="SameStep")
        if config.residual:
            venv = make_residual_vector_env(
                config.n_envs, config.env_id, expert=EXPERTS[config.env_id][config.expert], beta=config.beta,
                action_repeat=config.action_repeat, **kwargs,
            )
        else:
            venv = gym.make_vec(config.env_id, num_envs=config.n_envs, vectorization_mode="vector_entry_point", **kwargs)
        vec = VecMonitor(SB3VecEnv(venv))
    vec.seed(config.seed)
    return vec


def latest_checkpoint(run_dir: Path) -> tuple[Path, int] | None:
    """The newest ``checkpoints/model_<steps>_steps.zip`` of a run and its step count, or None."""
    found = []
    for path in (run_dir / CHECKPOINT_DIR).glob(f"{CHECKPOINT_PREFIX}_*_steps.zip"):
        match = re.fullmatch(rf"{CHECKPOINT_PREFIX}_(\d+)_steps\.zip", path.name)
        if match:
            found.append((int(match.group(1)), path))
    if not found:
        return None
    steps, path = max(found)
    return path, steps


def _buffer_path(run_dir: Path, steps: int) -> Path:
    return run_dir / CHECKPOINT_DIR / f"{CHECKPOINT_PREFIX}_replay_buffer_{steps}_steps.pkl"


def build_model(config: RunConfig, env: VecEnv, run_dir: Path) -> BaseAlgorithm:
    """A fresh model with the hyperparameters of :data:`agents.algorithms.HYPERPARAMETERS`."""
    params: dict[str, Any] = dict(HYPERPARAMETERS[config.algo])
    return ALGORITHMS[config.algo](
        "MlpPolicy", env, seed=config.seed, tensorboard_log=str(run_dir / "tb"), device="cpu", verbose=0, **params
    )


def resume_model(config: RunConfig, env: VecEnv, run_dir: Path) -> BaseAlgorithm:
    """The model of the newest checkpoint in ``run_dir`` (with its replay buffer for off-policy runs)."""
    found = latest_checkpoint(run_dir)
    if found is None:
        raise FileNotFoundError(f"no checkpoint under {run_dir / CHECKPOINT_DIR} to resume from")
    path, steps = found
    model = ALGORITHMS[config.algo].load(path, env=env, device="cpu", tensorboard_log=str(run_dir / "tb"))
    buffer = _buffer_path(run_dir, steps)
    if config.algo in OFF_POLICY:
        if not buffer.is_file():
            raise FileNotFoundError(f"checkpoint {path.name} has no replay buffer {buffer.name}")
        model.load_replay_buffer(buffer)
    return model


def save_checkpoint(model: BaseAlgorithm, run_dir: Path) -> Path:
    """Save the model (and replay buffer) under ``checkpoints/`` at its current step count."""
    steps = model.num_timesteps
    path = run_dir / CHECKPOINT_DIR / f"{CHECKPOINT_PREFIX}_{steps}_steps.zip"
    model.save(path)
    if hasattr(model, "replay_buffer") and model.replay_buffer is not None:
        model.save_replay_buffer(_buffer_path(run_dir, steps))
    return path


def train(config: RunConfig, run_dir: str | Path, resume: bool = False, progress_bar: bool = True) -> Path:
    """Train (or resume) the run in ``run_dir``; returns the path of the final ``model.zip``.

    Checkpoints every ``config.checkpoint_every`` agent steps; on Ctrl-C the model (and buffer) are
    saved as a checkpoint before the KeyboardInterrupt propagates, so ``resume=True`` continues from there.
    """
    import torch

    # 64x64 MLPs gain nothing from intra-op threads; one thread leaves the other core to the simulation
    # (and is several times faster than the default when the cores are busy).
    torch.set_num_threads(1)
    run_dir = Path(run_dir)
    config.validate()
    config.save(run_dir)
    env = make_training_vec_env(config)
    model = resume_model(config, env, run_dir) if resume else build_model(config, env, run_dir)
    remaining = config.timesteps - model.num_timesteps
    callback = CheckpointCallback(
        save_freq=max(1, config.checkpoint_every // config.n_envs),
        save_path=str(run_dir / CHECKPOINT_DIR),
        name_prefix=CHECKPOINT_PREFIX,
        save_replay_buffer=config.algo in OFF_POLICY,
    )
    try:
        if remaining > 0:
            model.learn(
                total_timesteps=remaining,
                callback=callback,
                progress_bar=progress_bar,
                reset_num_timesteps=not resume,
                tb_log_name="run",
            )
    except KeyboardInterrupt:
        saved = save_checkpoint(model, run_dir)
        print(f"\ninterrupted at {model.num_timesteps} steps; saved {saved}; continue with --resume {run_dir}")
        raise
    finally:
        env.close()
    save_checkpoint(model, run_dir)  # so that --resume with a larger budget continues from the end
    final = run_dir / MODEL_FILE
    model.save(final)
    return final
