"""Build the training env from a :class:`RunConfig`, train with checkpoints, resume, save on Ctrl-C."""

from __future__ import annotations

import re
from pathlib import Path

import gymnasium as gym
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from agents import hyperparameters
from agents.algorithms import ALGORITHMS, OFF_POLICY
from agents.checkpoints import CheckpointError, record, remove, verify
from agents.config import RunConfig, make_env
from agents.controller import MODEL_FILE

CHECKPOINT_DIR = "checkpoints"
CHECKPOINT_PREFIX = "model"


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
                config.n_envs, config.env_id, expert=config.expert_target, beta=config.beta,
                action_repeat=config.action_repeat, **kwargs,
            )
        else:
            venv = gym.make_vec(config.env_id, num_envs=config.n_envs, vectorization_mode="vector_entry_point", **kwargs)
        vec = VecMonitor(SB3VecEnv(venv))
    vec.seed(config.seed)
    return vec


def latest_checkpoint(run_dir: Path) -> tuple[Path, int] | None:
    """The newest ``checkpoints/model_<steps>_steps.zip`` of a run and its step count, or None.

    :param run_dir: the run directory
    """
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
    """The replay buffer file of the checkpoint at ``steps``.

    :param run_dir: the run directory
    :param steps: the checkpoint's step count
    """
    return run_dir / CHECKPOINT_DIR / f"{CHECKPOINT_PREFIX}_replay_buffer_{steps}_steps.pkl"


def build_model(config: RunConfig, env: VecEnv, run_dir: Path) -> BaseAlgorithm:
    """A fresh model with the run's hyperparameters (``config.hyperparams``, from
    ``agents/hyperparams/<algo>.yml`` and ``--hyperparams``)."""
    kwargs = hyperparameters.algorithm_kwargs(config.hyperparams)
    return ALGORITHMS[config.algo](
        "MlpPolicy", env, seed=config.seed, tensorboard_log=str(run_dir / "tb"), device="cpu", verbose=0, **kwargs
    )


def checkpoint_to_resume(run_dir: Path, algo: str) -> tuple[Path, Path | None]:
    """The newest checkpoint of a run and (for off-policy ``algo``) its replay buffer, each checked against
    the SHA-256 it was recorded with when written; nothing is unpickled.

    :param run_dir: the run directory
    :param algo: the run's algorithm (``sac``, ``td3``, ``ppo``)
    :raises FileNotFoundError: no checkpoint, or no replay buffer beside it
    :raises agents.checkpoints.CheckpointError: a file whose hash does not match or was never recorded; the
        message says whether an older checkpoint is intact (and how to resume from it)
    """
    found = latest_checkpoint(run_dir)
    if found is None:
        raise FileNotFoundError(f"no checkpoint under {run_dir / CHECKPOINT_DIR} to resume from")

    def checked(path: Path, steps: int) -> tuple[Path, Path | None]:
        verify(path)
        if algo not in OFF_POLICY:
            return path, None
        buffer = _buffer_path(run_dir, steps)
        if not buffer.is_file():
            raise FileNotFoundError(f"checkpoint {path.name} has no replay buffer {buffer.name}")
        verify(buffer)
        return path, buffer

    path, steps = found
    try:
        return checked(path, steps)
    except (CheckpointError, FileNotFoundError) as err:
        matches = (re.fullmatch(rf"{CHECKPOINT_PREFIX}_(\d+)_steps\.zip", p.name) for p in path.parent.iterdir())
        older = sorted(((int(m.group(1)), path.parent / m.group(0)) for m in matches if m and int(m.group(1)) < steps),
                       reverse=True)
        for older_steps, older_path in older:
            try:
                checked(older_path, older_steps)
            except (CheckpointError, FileNotFoundError):
                continue
            raise type(err)(f"{err}; the older checkpoint {older_path.name} is intact: move {path.name} (and its "
                            f"replay buffer) out of {path.parent} to resume from it") from None
        raise type(err)(f"{err}; no older checkpoint is intact to resume from instead: start a new run") from None


def resume_model(config: RunConfig, env: VecEnv, run_dir: Path) -> BaseAlgorithm:
    """The model of the newest checkpoint in ``run_dir`` (with its replay buffer for off-policy runs).

    Unpickles the checkpoint and the buffer (full SB3 state), after :func:`checkpoint_to_resume` checked
    their SHA-256.

    :param config: the run's configuration
    :param env: the training env the model continues in
    :param run_dir: the run directory
    """
    path, buffer = checkpoint_to_resume(run_dir, config.algo)
    model = ALGORITHMS[config.algo].load(path, env=env, device="cpu", tensorboard_log=str(run_dir / "tb"))
    if buffer is not None:
        model.load_replay_buffer(buffer)
    return model


def save_checkpoint(model: BaseAlgorithm, run_dir: Path) -> Path:
    """Save the model (and replay buffer) under ``checkpoints/`` at its current step count, record their
    SHA-256 in ``checkpoints/SHA256SUMS``, and delete the older replay buffers (the newest is the only one
    resume uses; older model checkpoints stay).

    :param model: the model being trained
    :param run_dir: the run directory
    """
    steps = model.num_timesteps
    path = run_dir / CHECKPOINT_DIR / f"{CHECKPOINT_PREFIX}_{steps}_steps.zip"
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    record(path)
    if getattr(model, "replay_buffer", None) is not None:
        buffer = _buffer_path(run_dir, steps)
        model.save_replay_buffer(buffer)
        record(buffer)
        for old in buffer.parent.glob(f"{CHECKPOINT_PREFIX}_replay_buffer_*_steps.pkl"):
            if old != buffer:
                remove(old)
    return path


class CheckpointEvery(BaseCallback):
    """Calls :func:`save_checkpoint` every ``every`` steps of the vector env (``n_envs`` agent steps each).

    :param every: vector-env steps between checkpoints
    :param run_dir: the run directory
    """

    def __init__(self, every: int, run_dir: Path) -> None:
        super().__init__()
        self.every, self.run_dir = every, run_dir

    def _on_step(self) -> bool:
        if self.n_calls % self.every == 0:
            save_checkpoint(self.model, self.run_dir)
        return True


def train(config: RunConfig, run_dir: str | Path, resume: bool = False, progress_bar: bool = True,
          threads: int = 1) -> Path:
    """Train (or resume) the run in ``run_dir``; returns the path of the final ``model.zip``.

    Checkpoints every ``config.checkpoint_every`` agent steps; on Ctrl-C the model (and buffer) are
    saved as a checkpoint before the KeyboardInterrupt propagates, so ``resume=True`` continues from there.

    :param config: the run's configuration
    :param run_dir: the run directory
    :param resume: continue from the newest checkpoint in ``run_dir``
    :param progress_bar: SB3's progress bar
    :param threads: torch's intra-op threads (a sweep gives a trial the CPUs Ray assigned it)
    """
    import torch

    # 64x64 MLPs gain nothing from intra-op threads; one thread (the default) leaves the other core to the
    # simulation (and is several times faster than torch's default when the cores are busy).
    torch.set_num_threads(threads)
    run_dir = Path(run_dir)
    config.validate()
    config.save(run_dir)
    env = make_training_vec_env(config)
    model = resume_model(config, env, run_dir) if resume else build_model(config, env, run_dir)
    remaining = config.timesteps - model.num_timesteps
    callbacks: list[BaseCallback] = [CheckpointEvery(max(1, config.checkpoint_every // config.n_envs), run_dir)]
    if config.monitor_every:
        from agents.monitor import MonitorCallback

        callbacks.append(MonitorCallback(config))
    callback = CallbackList(callbacks)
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
