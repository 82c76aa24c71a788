"""Throughput of the uavgym envs on this machine, and of the peer simulators that are installed.

    python benchmarks/throughput.py                    # all figures, ~1 min
    python benchmarks/throughput.py --quick            # shorter runs
    python benchmarks/throughput.py --json out.json    # also write the figures

Measures, in one run:

- the single env (``gym.make``, random actions from a pre-drawn block, reset on episode end), with the
  compiled kernels and with the pure-numpy path; the residual env with the paper's expert in the loop;
  the expert's own cost per call;
- the native vector env at N = 1, 16, 256, 4096, 16384 (random actions, NextStep autoreset): vector steps/s,
  env-steps/s (copies x steps) and physics-steps/s (env-steps x RK4 sub-steps), ns per env-step, also on
  two threads at large N; the residual vector env with the batched expert;
- memory per copy (tracemalloc: what the vector env holds and what a step allocates, per copy);
- the fraction of wall time spent in env stepping during a short residual-SAC run (``train.py``'s setup);
- RotorPy, PyFlyt and crazyflow, each when importable (never installed by this script).

Rates are given per wall-clock second and per CPU second of this process (the machine may be shared:
the load average is printed; CPU-time rates are less sensitive to other processes).
"""

from __future__ import annotations

import argparse
import importlib.metadata
import importlib.util
import json
import os
import platform
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path
from typing import Any, Callable

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import gymnasium as gym  # noqa: E402

import uavgym  # noqa: E402,F401  (registers the ids)
from uavgym import kernels  # noqa: E402
from uavgym.manifest import PLANTS  # noqa: E402

ENV_ID = "uavgym/QuadrotorAttitude-v0"
RESIDUAL_ID = "uavgym/QuadrotorAttitude-Residual-v0"
OTHER_IDS = tuple(plant.env_id for plant in PLANTS if plant.env_id != ENV_ID)
"""The other plants of the manifest (each with its compiled step): single env and vector env at N = 256 and 4096."""
SIZES = (1, 16, 256, 4096, 16384)


# ---------------------------------------------------------------------- helpers


def machine() -> dict[str, Any]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = {}
    for name in ("numpy", "numba", "gymnasium", "stable_baselines3", "torch"):
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "cpu": cpu,
        "logical_cores": os.cpu_count(),
        "affinity_cores": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "python": platform.python_version(),
        "kernels": kernels.enabled(),
        **versions,
    }


def timed(step: Callable[[int], None], seconds: float, min_calls: int = 3, chunk: int = 1) -> dict[str, float]:
    """Call ``step(i)`` for ``seconds`` of wall time (at least ``min_calls`` times); calls per wall/CPU second."""
    calls = 0
    wall0, cpu0 = time.perf_counter(), time.process_time()
    deadline = wall0 + seconds
    while True:
        for _ in range(chunk):
            step(calls)
            calls += 1
        if calls >= min_calls and time.perf_counter() >= deadline:
            break
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    return {"calls": calls, "wall_s": wall, "cpu_s": cpu, "per_wall_s": calls / wall, "per_cpu_s": calls / max(cpu, 1e-9)}


def action_block(shape: tuple[int, ...], count: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1.0, 1.0, shape).astype(np.float32) for _ in range(count)]


# ---------------------------------------------------------------------- uavgym single env


def bench_single(env_id: str, seconds: float, use_kernel: bool = True) -> dict[str, Any]:
    env = gym.make(env_id)
    batch = env.unwrapped.batch  # the plain env's, also under the residual wrapper
    if hasattr(batch, "use_kernel"):  # a plant without the switch has one path (compiled unless UAVGYM_NUMBA=0)
        batch.use_kernel = use_kernel and batch.use_kernel
    acts = action_block(env.action_space.shape, 4096)
    env.reset(seed=0)
    for i in range(20):  # warm up (compiles the kernels on first use)
        env.step(acts[i])
    env.reset(seed=0)
    episodes = [0]

    def step(i: int) -> None:
        _, _, terminated, truncated, _ = env.step(acts[i % len(acts)])
        if terminated or truncated:
            env.reset()
            episodes[0] += 1

    r = timed(step, seconds, chunk=64)
    substeps = batch.substeps
    return {
        "steps_per_s": r["per_wall_s"],
        "steps_per_cpu_s": r["per_cpu_s"],
        "physics_steps_per_s": r["per_wall_s"] * substeps,
        "us_per_step": 1e6 / r["per_wall_s"],
        "episodes": episodes[0],
        "steps": r["calls"],
        "kernels": kernels.enabled() and bool(getattr(batch, "use_kernel", True)),  # a plant without the switch always runs compiled
    }


def bench_expert(seconds: float) -> dict[str, Any]:
    from baselines.quadrotor_attitude import FiniteTimeBackstepping

    env = gym.make(ENV_ID)
    env.reset(seed=0)
    base = env.unwrapped
    expert = FiniteTimeBackstepping(base.control_spec, 1)
    m = base.measurement
    expert.act(m)
    r = timed(lambda i: expert.act(m), seconds, chunk=64)
    return {"us_per_act": 1e6 / r["per_wall_s"], "us_per_act_cpu": 1e6 / r["per_cpu_s"]}


# ---------------------------------------------------------------------- uavgym vector env


def bench_vector(env_id: str, n: int, seconds: float, threads: int = 1) -> dict[str, Any]:
    kwargs: dict[str, Any] = {}
    if threads > 1:
        kwargs["threads"] = threads
    envs = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    acts = action_block((n,) + envs.single_action_space.shape, 4)
    envs.reset(seed=0)
    for i in range(3):
        envs.step(acts[i % 4])
    ends = [0]

    def step(i: int) -> None:
        _, _, terminated, truncated, _ = envs.step(acts[i % 4])
        ends[0] += int(np.count_nonzero(terminated | truncated))

    r = timed(step, seconds, min_calls=5)
    substeps = envs.unwrapped.batch.substeps
    envs.close()
    return {
        "num_envs": n,
        "threads": threads,
        "vector_steps_per_s": r["per_wall_s"],
        "env_steps_per_s": r["per_wall_s"] * n,
        "env_steps_per_cpu_s": r["per_cpu_s"] * n,
        "physics_steps_per_s": r["per_wall_s"] * n * substeps,
        "physics_steps_per_cpu_s": r["per_cpu_s"] * n * substeps,
        "ns_per_env_step": 1e9 / (r["per_wall_s"] * n),
        "ns_per_env_step_cpu": 1e9 / (r["per_cpu_s"] * n),
        "episode_ends": ends[0],
    }


def bench_kernel(n: int, seconds: float) -> dict[str, Any]:
    """The floor: the compiled RK4 plant kernel alone (no reward, observation or Python glue) at N copies."""
    if not kernels.enabled():
        return {"skipped": "kernels are off"}
    from uavgym.kernels import quadrotor_attitude as kernel

    envs = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point")
    envs.reset(seed=0)
    b = envs.unwrapped.batch
    u = np.full((n, 3), 0.1)
    out = np.empty_like(b.x)
    args = (b.x, u, b.J, b.disturbance.params, True, b.t, b.dt, b.substeps, out)
    kernel.integrate_zoh(*args)
    r = timed(lambda i: kernel.integrate_zoh(*args), seconds, min_calls=5)
    return {
        "num_envs": n,
        "physics_steps_per_s": r["per_wall_s"] * n * b.substeps,
        "physics_steps_per_cpu_s": r["per_cpu_s"] * n * b.substeps,
        "ns_per_physics_step_cpu": 1e9 / (r["per_cpu_s"] * n * b.substeps),
    }


def bench_memory(sizes: tuple[int, int] = (1024, 16384)) -> dict[str, Any]:
    """Bytes per copy that the vector env holds after reset + 5 steps, and that a step allocates at peak."""
    held, peak = {}, {}
    for n in sizes:
        envs = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point")
        acts = action_block((n, 3), 2)
        envs.reset(seed=0)
        envs.step(acts[0])
        tracemalloc.start()
        envs.close()
        envs = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point")
        envs.reset(seed=0)
        for i in range(5):
            out = envs.step(acts[i % 2])
        held[n], peak[n] = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        del out
        envs.close()
    a, b = sizes
    return {
        "bytes_per_copy_held": (held[b] - held[a]) / (b - a),
        "bytes_per_copy_peak": (peak[b] - peak[a]) / (b - a),
        "fixed_bytes_held": held[a] - a * (held[b] - held[a]) / (b - a),
        "method": f"tracemalloc, N = {a} vs {b}, after reset + 5 steps (obs, infos and state of the last step)",
    }


# ---------------------------------------------------------------------- env share of a training run


def bench_training(train_steps: int, algo: str = "ppo") -> dict[str, Any]:
    """A residual run as train.py sets it up (the hyperparameter file's n_envs and settings for the attitude
    env): agent steps per second of ``model.learn`` and the share of its wall time spent stepping the envs."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    from agents.config import RunConfig
    from agents.training import build_model, make_training_vec_env

    class Timer(VecEnvWrapper):
        def __init__(self, venv):
            super().__init__(venv)
            self.env_s = 0.0

        def reset(self):
            t = time.perf_counter()
            out = self.venv.reset()
            self.env_s += time.perf_counter() - t
            return out

        def step_wait(self):
            t = time.perf_counter()
            out = self.venv.step_wait()
            self.env_s += time.perf_counter() - t
            return out

    import torch

    torch.set_num_threads(1)  # as agents.training.train does
    config = RunConfig(algo=algo, timesteps=train_steps, monitor_every=0)
    config.validate()  # the budget, n_envs and hyperparameters of agents/hyperparams/<algo>.yml
    env = Timer(make_training_vec_env(config))
    with tempfile.TemporaryDirectory() as tmp:
        model = build_model(config, env, Path(tmp))
        model.tensorboard_log = None
        t0 = time.perf_counter()
        model.learn(total_timesteps=config.timesteps, progress_bar=False)
        wall = time.perf_counter() - t0
    return {
        "algorithm": f"{algo} (residual, agents/hyperparams/{algo}.yml)",
        "n_envs": config.n_envs,
        "agent_steps": model.num_timesteps,
        "agent_steps_per_s": model.num_timesteps / wall,
        "env_fraction": env.env_s / wall,
        "total_wall_s": wall,
    }


# ---------------------------------------------------------------------- peers (optional)


def bench_peers(seconds: float) -> dict[str, Any]:
    peers: dict[str, Any] = {}

    def single_env(make: Callable[[], Any]) -> dict[str, Any]:
        env = make()
        env.reset(seed=0)
        env.action_space.seed(0)
        acts = [env.action_space.sample() for _ in range(256)]

        def step(i: int) -> None:
            out = env.step(acts[i % len(acts)])
            if out[2] or out[3]:
                env.reset()

        r = timed(step, seconds, chunk=16)
        return {"steps_per_s": r["per_wall_s"], "steps_per_cpu_s": r["per_cpu_s"]}

    if importlib.util.find_spec("PyFlyt") is None:
        peers["PyFlyt"] = "skipped: not installed (pip install PyFlyt in a separate environment)"
    else:
        try:
            import PyFlyt.gym_envs  # noqa: F401

            env_id = next(i for i in ("PyFlyt/QuadX-Hover-v4", "PyFlyt/QuadX-Hover-v3", "PyFlyt/QuadX-Hover-v2") if i in gym.registry)
            peers["PyFlyt"] = {"env": env_id, **single_env(lambda: gym.make(env_id))}
        except Exception as err:  # a peer's API we do not control
            peers["PyFlyt"] = f"failed: {type(err).__name__}: {err}"

    if importlib.util.find_spec("rotorpy") is None:
        peers["RotorPy"] = "skipped: not installed (pip install rotorpy in a separate environment)"
    else:
        try:
            import rotorpy.learning.quadrotor_environments  # noqa: F401

            peers["RotorPy"] = {"env": "Quadrotor-v0", **single_env(lambda: gym.make("Quadrotor-v0"))}
        except Exception as err:
            peers["RotorPy"] = f"failed: {type(err).__name__}: {err}"

    if importlib.util.find_spec("crazyflow") is None:
        peers["crazyflow"] = "skipped: not installed (pip install crazyflow in a separate environment)"
    else:
        try:
            import crazyflow  # noqa: F401
            from crazyflow.sim import Sim

            out: dict[str, Any] = {}
            sim = Sim(n_worlds=4096, device="cpu")
            sim.reset()
            sim.step(1)
            r = timed(lambda i: sim.step(1), seconds)
            out["sim_steps_per_s_N4096"] = r["per_wall_s"] * 4096
            peers["crazyflow"] = out
        except Exception as err:
            peers["crazyflow"] = f"failed: {type(err).__name__}: {err}"
    return peers


# ---------------------------------------------------------------------- report


def fmt(x: float) -> str:
    if x >= 1e6:
        return f"{x / 1e6:.2f} M"
    if x >= 1e3:
        return f"{x / 1e3:.1f} k"
    return f"{x:.0f}"


def report(res: dict[str, Any]) -> str:
    m = res["machine"]
    lines = [
        f"machine: {m['cpu']}, {m['logical_cores']} logical cores, load average {', '.join(f'{x:.2f}' for x in m['load_average'] or [])} "
        f"(at start; {', '.join(f'{x:.2f}' for x in res.get('load_average_end') or [])} at end); python {m['python']}, "
        f"numpy {m['numpy']}, numba {m['numba']}, kernels {'on' if m['kernels'] else 'off'}",
        "",
        "| what | steps/s (wall) | steps/s (CPU) | physics-steps/s (wall) | us/step |",
        "|---|---:|---:|---:|---:|",
    ]
    for key, label in (
        ("single", "single env, random actions"),
        ("single_numpy", "single env, random actions, pure-numpy path"),
        ("residual", "residual env (expert in the loop), random corrections"),
    ):
        if key in res:
            r = res[key]
            lines.append(
                f"| {label} | {fmt(r['steps_per_s'])} | {fmt(r['steps_per_cpu_s'])} | {fmt(r['physics_steps_per_s'])} | {r['us_per_step']:.1f} |"
            )
    for env_id, r in res.get("other_single", {}).items():
        lines.append(
            f"| {env_id}, single env, random actions | {fmt(r['steps_per_s'])} | {fmt(r['steps_per_cpu_s'])} | "
            f"{fmt(r['physics_steps_per_s'])} | {r['us_per_step']:.1f} |"
        )
    if "expert" in res:
        lines.append(f"| the expert alone (FiniteTimeBackstepping.act, N = 1) | {fmt(1e6 / res['expert']['us_per_act'])} | "
                     f"{fmt(1e6 / res['expert']['us_per_act_cpu'])} | | {res['expert']['us_per_act']:.1f} |")
    lines += [
        "",
        "| vector env | N | threads | env-steps/s (wall) | env-steps/s (CPU) | physics-steps/s (wall) | physics-steps/s (CPU) | ns/env-step (wall) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in res.get("vector", []):
        lines.append(
            f"| {r['env']} | {r['num_envs']} | {r['threads']} | {fmt(r['env_steps_per_s'])} | {fmt(r['env_steps_per_cpu_s'])} | "
            f"{fmt(r['physics_steps_per_s'])} | {fmt(r['physics_steps_per_cpu_s'])} | {r['ns_per_env_step']:.0f} |"
        )
    if "kernel" in res and "physics_steps_per_s" in res["kernel"]:
        k = res["kernel"]
        lines += ["", f"floor: the RK4 plant kernel alone (uavgym.kernels.quadrotor_attitude.integrate_zoh) at N = {k['num_envs']}: "
                      f"{fmt(k['physics_steps_per_s'])} physics-steps/s wall, {fmt(k['physics_steps_per_cpu_s'])} per CPU second "
                      f"({k['ns_per_physics_step_cpu']:.0f} ns per copy and RK4 step)"]
    if "memory" in res:
        mem = res["memory"]
        lines += ["", f"memory per copy: {mem['bytes_per_copy_held']:.0f} B held, {mem['bytes_per_copy_peak']:.0f} B at a step's peak "
                      f"({mem['method']})"]
    if "training" in res:
        tr = res["training"]
        if isinstance(tr, dict):
            lines += ["", f"training: {tr['algorithm']}, n_envs {tr['n_envs']}: {fmt(tr['agent_steps_per_s'])} agent steps/s "
                          f"({tr['agent_steps']} steps in {tr['total_wall_s']:.1f} s); env stepping is "
                          f"{100 * tr['env_fraction']:.1f} % of wall time"]
        else:
            lines += ["", f"training: {tr}"]
    lines += ["", "peers:"]
    for name, r in res.get("peers", {}).items():
        lines.append(f"- {name}: {r if isinstance(r, str) else json.dumps(r)}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    p.add_argument("--quick", action="store_true", help="shorter runs (noisier figures)")
    p.add_argument("--seconds", type=float, default=None, help="wall seconds per measurement (default 1.5, --quick 0.4)")
    p.add_argument("--sizes", default=",".join(map(str, SIZES)), help="vector env sizes (default %(default)s)")
    p.add_argument("--train-steps", type=int, default=None, help="agent steps of the training benchmark (train.py's default, residual PPO; default 200000, --quick 50000; 0: skip)")
    p.add_argument("--no-peers", action="store_true", help="do not look for the peer simulators")
    args = p.parse_args(argv)
    seconds = args.seconds if args.seconds is not None else (0.4 if args.quick else 1.5)
    train_steps = args.train_steps if args.train_steps is not None else (50_000 if args.quick else 200_000)
    sizes = [int(s) for s in args.sizes.split(",") if s]

    res: dict[str, Any] = {"machine": machine(), "seconds_per_measurement": seconds}
    print(f"benchmarking on {res['machine']['cpu']} ({res['machine']['logical_cores']} cores), {seconds} s per figure ...", flush=True)
    res["single"] = bench_single(ENV_ID, seconds)
    res["single_numpy"] = bench_single(ENV_ID, seconds, use_kernel=False)
    res["residual"] = bench_single(RESIDUAL_ID, seconds)
    res["expert"] = bench_expert(seconds / 2)
    res["vector"] = []
    for n in sizes:
        res["vector"].append({"env": ENV_ID, **bench_vector(ENV_ID, n, seconds)})
        print(f"  vector N = {n}: {fmt(res['vector'][-1]['physics_steps_per_s'])} physics-steps/s", flush=True)
    two = (os.cpu_count() or 1) >= 2
    for n in [s for s in sizes if s >= 4096] if two else []:
        res["vector"].append({"env": ENV_ID, **bench_vector(ENV_ID, n, seconds, threads=2)})
    for n in [s for s in sizes if s in (256, 4096)]:
        res["vector"].append({"env": RESIDUAL_ID, **bench_vector(RESIDUAL_ID, n, seconds)})
    res["other_single"] = {env_id: bench_single(env_id, seconds) for env_id in OTHER_IDS}
    for env_id in OTHER_IDS:
        for n in [s for s in sizes if s in (256, 4096)]:
            res["vector"].append({"env": env_id, **bench_vector(env_id, n, seconds)})
    res["kernel"] = bench_kernel(4096, seconds)
    res["memory"] = bench_memory()
    if train_steps > 0:
        try:
            res["training"] = bench_training(train_steps)
        except Exception as err:  # torch/SB3 missing
            res["training"] = f"skipped: {type(err).__name__}: {err}"
    res["peers"] = {} if args.no_peers else bench_peers(seconds)
    res["load_average_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    print()
    print(report(res))
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
