"""What a user watches while a run trains: the env's paper metrics on held-out seeds, in TensorBoard."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from agents.config import RunConfig


class MonitorCallback(BaseCallback):
    """Every ``config.monitor_every`` agent steps, runs the current policy (deterministic, through the same
    numpy :class:`~agents.actor.Actor` as the final evaluation) on the monitoring seeds (:attr:`RunConfig.monitor_seed_range`, held out from training and
    apart from the evaluation seeds) and logs each of the env's episode metrics, averaged over the seeds, as
    ``monitor/<metric>``; the expert's values on the same seeds are logged once as ``monitor/expert_<metric>``
    so the two curves can be compared.

    :param config: the run's validated configuration
    """

    def __init__(self, config: RunConfig) -> None:
        super().__init__()
        self.config = config
        self._next = config.monitor_every

    def _metrics(self, factory: Any) -> dict[str, float]:
        from uavgym.evaluation import evaluate

        result = evaluate(self.config.env_id, {"c": factory}, scenario=self.config.eval_scenario,
                          seeds=self.config.monitor_seed_range)
        return {k: float(np.mean(v)) for k, v in result.values["c"].items()}

    def _on_training_start(self) -> None:
        self._next = self.num_timesteps + self.config.monitor_every
        if self.config.residual:
            from uavgym.control import resolve

            for key, value in self._metrics(resolve(self.config.expert_target)).items():
                self.logger.record(f"monitor/expert_{key}", value)

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.config.monitor_every
            from agents.controller import TrainedController, actor_of

            config = self.config
            state = {name: tensor.detach().cpu().numpy() for name, tensor in self.model.policy.state_dict().items()}
            actor = actor_of(config, state, "the policy being trained")
            metrics = self._metrics(lambda spec, n=1: TrainedController(actor, config, spec, n))
            for key, value in metrics.items():
                self.logger.record(f"monitor/{key}", value)
        return True
