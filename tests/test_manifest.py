"""The manifest (uavgym.manifest.PLANTS) is the one list of plants: the registry, EXPERTS, PAPERS and the
contract tables are made from it, and a toy plant added through a PlantSpec alone gets both ids, a native
vector env and a residual env that meet the env contract."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import uavgym  # noqa: F401  (registers the ids)
from baselines import EXPERTS
from baselines.reproduction import PAPERS
from uavgym.control import Measurement, Restarts, resolve
from uavgym.manifest import PLANTS, PlantSpec, plant


class HoldZero:
    """A PD law for the toy double integrator of tests/test_plant_batch.py: F = -4 x - 2 v (N)."""

    def __init__(self, spec, num_envs: int = 1) -> None:
        self.restarts = Restarts(num_envs)

    def reset(self, seed=None, mask=None) -> None:
        self.restarts.request(mask)

    def act(self, m: Measurement) -> np.ndarray:
        self.restarts.take(m.first)
        return -4.0 * m.y[:, :1] - 2.0 * m.y[:, 1:2]


TOY = PlantSpec(name="double_integrator", env_id="uavgymtest/DoubleIntegrator-v0",
                env="test_plant_batch:DoubleIntegratorEnv", paper="999", title="a toy double integrator",
                experts={"paper": "test_manifest:HoldZero"}, reproduction="", doc="tests/test_plant_batch.py")


def test_the_registry_the_controller_table_and_the_papers_are_the_manifests():
    registered = {k for k in gym.registry if k.startswith("uavgym/")}
    assert registered == {p.env_id for p in PLANTS} | {p.residual_id for p in PLANTS}
    assert EXPERTS == {p.env_id: dict(p.experts) for p in PLANTS}
    assert PAPERS == {p.paper: (p.reproduction, p.title) for p in PLANTS}
    for p in PLANTS:
        assert gym.spec(p.residual_id).kwargs == {"env_id": p.env_id, "expert": p.experts["paper"]}
        assert gym.spec(p.env_id).vector_entry_point == p.vector_entry_point
        assert resolve(p.env).__module__ == f"uavgym.envs.{p.name}"  # one name per plant across folders
        assert hasattr(importlib.import_module(p.scenarios), "SCENARIOS")
        assert all(callable(resolve(target)) for target in p.experts.values())
        assert hasattr(importlib.import_module(p.reproduction), "plan")
        assert plant(p.residual_id) is p and plant(p.env_id) is p
    with pytest.raises(KeyError, match="no uavgym plant has the id"):
        plant("uavgym/Nope-v0")


@pytest.mark.parametrize("p", PLANTS, ids=lambda p: p.name)
def test_one_name_per_plant(p):
    """A plant's name is its id's in snake case (QuadrotorTrajectory-v0: quadrotor_trajectory) and names its
    module in every folder, its expert kernel and its test file; its classes and its page are named after the id."""
    stem = p.env_id.split("/")[1].removesuffix("-v0")
    assert p.name == re.sub(r"(?<!^)(?=[A-Z])", "_", stem).lower()
    env = resolve(p.env)
    assert (env.__module__, env.__name__) == (f"uavgym.envs.{p.name}", f"{stem}Env")
    assert type(gym.make(p.env_id).unwrapped.batch).__name__ == f"{stem}Batch"
    for module in (f"uavgym.plants.{p.name}", f"uavgym.kernels.{p.name}", f"baselines.kernels_{p.name}", p.scenarios):
        importlib.import_module(module)
    assert all(target.startswith(f"baselines.{p.name}") for target in p.experts.values())
    root = Path(__file__).resolve().parents[1]
    assert (root / "tests" / f"test_{p.name}.py").is_file()
    assert (root / "docs" / "envs" / f"{stem}.md").is_file()


@pytest.mark.parametrize("fields, message", [
    ({"env_id": "uavgymtest/Toy-Residual-v0"}, "plain env id"),
    ({"experts": {"pd": "m:C"}}, "first controller must be the paper's expert"),
    ({"paper": "12"}, "three digits"),
])
def test_a_malformed_entry_is_refused(fields, message):
    import dataclasses

    with pytest.raises(ValueError, match=message):
        dataclasses.replace(TOY, **fields)


def test_a_toy_plant_added_through_its_manifest_entry_alone_meets_the_env_contract():
    TOY.register()
    try:
        env = gym.make(TOY.env_id).unwrapped
        check_env(env, skip_render_check=True)
        residual = gym.make(TOY.residual_id).unwrapped
        assert residual.spec.id == TOY.residual_id
        check_env(residual, skip_render_check=True)
        sb3_check_env(residual, warn=False)

        n = 3
        envs = gym.make_vec(TOY.env_id, num_envs=n, vectorization_mode="vector_entry_point")
        obs, _ = envs.reset(seed=7)
        for i in range(n):
            assert obs[i].tobytes() == gym.make(TOY.env_id).reset(seed=7 + i)[0].tobytes()

        # the residual vector env with a zero correction flies the expert: the toy's error shrinks to the push
        rvec = gym.make_vec(TOY.residual_id, num_envs=n, vectorization_mode="vector_entry_point")
        robs, _ = rvec.reset(seed=7)
        start = np.abs(robs[:, 0]).copy()
        for _ in range(20):
            robs, reward, terminated, truncated, _ = rvec.step(np.zeros((n, 1), dtype=np.float32))
            assert not terminated.any() and np.all((0 <= reward) & (reward <= 1))
        assert np.all(np.abs(robs[:, 0]) < np.maximum(start, 0.1))
    finally:
        for env_id in (TOY.env_id, TOY.residual_id):
            gym.registry.pop(env_id, None)
