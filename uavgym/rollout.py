"""Run one controller through one episode of an env and record what the metrics need."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from uavgym.control import Controller


def rollout(env: gym.Env, controller: Controller, seed: int | None = None) -> dict[str, Any]:
    """One episode of ``controller`` (built for this env, N = 1) on ``env``, recorded.

    The controller sees only ``env.unwrapped.measurement``; its physical output is normalised and clipped
    to the action space (the clip is the actuator saturation, so nothing is lost). Returned arrays:

    - ``time`` (K+1,), and every per-sample truth key of the env's info (``tracking_error``, ...), with
      the reset sample first;
    - ``applied_input``, ``commanded_input`` (the controller's own output, before saturation),
      ``saturated`` (K, m): one row per control period;
    - ``estimate`` (K, m) and ``estimate_time`` (K,), when the controller exposes ``disturbance_estimate``;
    - ``reward`` (K,), ``termination`` (str or None), ``steps`` (K).
    """
    base = env.unwrapped
    spec = base.control_spec
    controller.reset(seed=seed)
    _, info = env.reset(seed=seed)
    samples: dict[str, list[np.ndarray]] = {k: [np.asarray(v)] for k, v in info.items()}
    inputs: dict[str, list[np.ndarray]] = {"applied_input": [], "commanded_input": [], "saturated": []}
    estimates: list[np.ndarray] = []
    estimate_time: list[float] = []
    rewards: list[float] = []
    termination = None
    while True:
        m = base.measurement
        u = np.asarray(controller.act(m))[0]
        if hasattr(controller, "disturbance_estimate"):
            estimates.append(np.array(controller.disturbance_estimate[0]))
            estimate_time.append(float(m.t[0]))
        action = np.clip(spec.normalize(u), -1.0, 1.0).astype(np.float32)
        _, reward, terminated, truncated, info = env.step(action)
        rewards.append(float(reward))
        inputs["applied_input"].append(info["applied_input"])
        inputs["commanded_input"].append(u)
        inputs["saturated"].append((u >= spec.input_high) | (u <= spec.input_low))
        for k in samples:
            samples[k].append(np.asarray(info[k]))
        if terminated or truncated:
            termination = info.get("termination")
            break
    out: dict[str, Any] = {k: np.stack(v) for k, v in samples.items()}
    out.update({k: np.stack(v) for k, v in inputs.items()})
    if estimates:
        out["estimate"] = np.stack(estimates)
        out["estimate_time"] = np.asarray(estimate_time)
    out["reward"] = np.asarray(rewards)
    out["termination"] = termination
    out["steps"] = len(rewards)
    return out
