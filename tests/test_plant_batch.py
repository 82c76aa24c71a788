"""A toy plant added through the base alone (uavgym.envs.batch.PlantBatch): a double integrator with its
derivatives, control spec, draws, reference, observation and truth, nothing else; the env contract on it
(gymnasium's check_env, the vector env copy by copy equal to the single env seeded s + i), and the parts
of the step the base writes once (saturation, envelope, bookkeeping, reward, effects)."""

from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from uavgym import perturbations
from uavgym.control import ControlSpec, Measurement, resolve
from uavgym.effects.disturbances import StepDisturbance, StepDisturbanceState
from uavgym.effects.noise import MeasurementNoiseState
from uavgym.envs.base import BatchEnv
from uavgym.envs import batch as batch_module
from uavgym.envs.batch import NON_FINITE, BatchStep, PlantBatch
from uavgym.manifest import PLANTS
from uavgym.render import Scene
from uavgym.rewards import TrackingReward
from uavgym.vector import vector_env_class


@dataclass(frozen=True)
class Mass:
    """A point mass m (kg) pushed by a force limited to +-force_limit (N)."""

    mass: float = 2.0
    force_limit: float = 1.0


@dataclass(frozen=True)
class ToyScenario:
    """Hold x = 0 from a random start x(0) ~ U(-spread, spread) m, under a force step."""

    name: str = "toy"
    duration: float = 0.5
    control_period: float = 0.02
    physics_step: float = 0.01
    spread: float = 0.5
    push: StepDisturbance | None = StepDisturbance(amplitude=(0.3,), time=0.2)
    measurement_noise: tuple[float, ...] | None = None
    plant: Mass = Mass()

    @property
    def num_steps(self) -> int:
        return int(round(self.duration / self.control_period))


class DoubleIntegratorBatch(PlantBatch):
    """x = [position (m), velocity (m/s)], m x_ddot = sat(u) + d."""

    scenario_type = ToyScenario
    termination_reasons = {NON_FINITE: "non-finite state", 2: "position beyond 3 m"}
    default_reward = TrackingReward(error_scale=0.1)
    state_size = 2
    envelope = ((slice(0, 1), 3.0),)

    def control_spec(self) -> ControlSpec:
        limit = self.scenario.plant.force_limit
        return ControlSpec(dt=self.dt, input_low=np.array([-limit]), input_high=np.array([limit]),
                           model=self.scenario.plant, input_names=("F",), observe=self.observation, observation_size=3)

    def setup(self) -> None:
        sc = self.scenario
        self.disturbance = StepDisturbanceState(sc.push, self.num_envs) if sc.push is not None else None
        if sc.measurement_noise is not None:
            self.noise = MeasurementNoiseState(sc.measurement_noise, self.num_envs)

    def draw_copy(self, rng, row) -> None:
        self.x[row] = [rng.uniform(-self.scenario.spread, self.scenario.spread), 0.0]

    def derivatives(self, x, u, t):
        force = u[:, 0] if self.disturbance is None else u[:, 0] + self.disturbance.value(t)[:, 0]
        return np.stack([x[:, 1], force / self.scenario.plant.mass], axis=1)

    def reference_rows(self, rows):
        return np.zeros((self.t[rows].shape[0], 3, 1))

    def observation(self, m: Measurement) -> np.ndarray:
        return np.concatenate([m.y, m.last_input / self.scenario.plant.force_limit], axis=1).astype(np.float32)

    def truth(self, rows=None):
        r = slice(None) if rows is None else np.asarray(rows, dtype=int)
        return {"time": self.t[r].copy(), "position": self.x[r, :1].copy(), "tracking_error": self.x[r, :1].copy()}


class DoubleIntegratorEnv(BatchEnv):
    """The toy plant's env: the base's constructor and nothing else but a frame."""

    batch_type = DoubleIntegratorBatch
    headline_metric = "rms"

    def __init__(self, scenario: ToyScenario = ToyScenario(), reward=None, render_mode=None) -> None:
        super().__init__(scenario, reward, render_mode)

    def _scene(self, truth, last_input) -> Scene:
        return Scene(body="quadrotor", attitude=np.eye(3), errors=truth["tracking_error"], progress=truth["time"] / 0.5)


def test_the_toy_plant_passes_gymnasiums_env_checker():
    env = DoubleIntegratorEnv()
    check_env(env, skip_render_check=True)
    assert env.termination_reasons[2] == "position beyond 3 m" and env.default_reward.error_scale == 0.1
    assert env.params == Mass() and env.action_space.shape == (1,) and env.observation_space.shape == (3,)


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_the_toy_vector_env_is_the_single_env_copy_by_copy(mode):
    n, steps = 3, 40  # 25-step episodes: every copy restarts at least once
    envs = vector_env_class(DoubleIntegratorEnv)(num_envs=n, autoreset_mode=mode)
    singles = [DoubleIntegratorEnv() for _ in range(n)]
    obs, _ = envs.reset(seed=5)
    for i, env in enumerate(singles):
        assert obs[i].tobytes() == env.reset(seed=5 + i)[0].tobytes()
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, n, 1)).astype(np.float32)
    pending = [None] * n  # NextStep: the first observation a copy returns on the step after it ended
    restarts = 0
    for a in actions:
        obs, reward, terminated, truncated, info = envs.step(a)
        for i, env in enumerate(singles):
            if pending[i] is not None:
                assert obs[i].tobytes() == pending[i].tobytes() and reward[i] == 0.0
                assert not (terminated[i] or truncated[i])
                pending[i] = None
                continue
            o, r, te, tr, inf = env.step(a[i])
            assert (float(reward[i]), bool(terminated[i]), bool(truncated[i])) == (r, te, tr)
            if not (te or tr):
                assert obs[i].tobytes() == o.tobytes() and info["position"][i].tobytes() == inf["position"].tobytes()
                continue
            restarts += 1
            if mode == "SameStep":
                assert info["final_obs"][i].tobytes() == o.tobytes()
                assert obs[i].tobytes() == env.reset()[0].tobytes()
            else:
                assert obs[i].tobytes() == o.tobytes()
                pending[i] = env.reset()[0]
    assert restarts >= n


def test_the_base_writes_the_step_once():
    """Saturation to the input range, the RK4 period, the push (an effect), the envelope, the bookkeeping
    and the reward: what a plant that gives only its derivatives gets."""
    scenario = ToyScenario(spread=0.0, duration=0.1)
    batch = DoubleIntegratorBatch(scenario, 2)
    batch.reset([np.random.default_rng(0), np.random.default_rng(1)], [0, 1])
    out = batch.step(np.array([[5.0], [-0.5]]))
    assert isinstance(out, BatchStep)
    assert out.info["applied_input"].tolist() == [[1.0], [-0.5]] and out.info["saturated"].tolist() == [[True], [False]]
    # x(T) = F T^2 / (2 m) exactly for a constant force (RK4 is exact on a double integrator)
    np.testing.assert_allclose(batch.x[:, 0], np.array([1.0, -0.5]) * 0.02**2 / 4.0, rtol=1e-12)
    assert batch.t.tolist() == [0.02, 0.02] and not batch.first.any() and out.code.tolist() == [0, 0]
    expected = TrackingReward(error_scale=0.1)(batch.x[:, :1], np.array([1.0, 0.25]), out.info["saturated"], out.code)
    assert out.reward.tolist() == expected.tolist()
    for _ in range(4):
        out = batch.step(np.zeros((2, 1)))
    assert out.truncated.all()  # 0.1 s = 5 steps
    batch.x[0, 0], batch.x[1, 0] = 3.5, np.nan
    assert batch.termination_code(batch.x).tolist() == [2, NON_FINITE]
    with pytest.raises(ValueError, match="shape"):
        batch.step(np.zeros((3, 1)))
    with pytest.raises(TypeError, match="ToyScenario"):
        DoubleIntegratorBatch("toy", 1)


def test_the_push_acts_from_its_instant_and_noise_only_reaches_the_measurement():
    quiet = DoubleIntegratorBatch(ToyScenario(spread=0.0, push=None), 1)
    pushed = DoubleIntegratorBatch(ToyScenario(spread=0.0), 1)
    noisy = DoubleIntegratorBatch(dataclasses.replace(ToyScenario(spread=0.0, push=None), measurement_noise=(0.01, 0.0)), 1)
    for b in (quiet, pushed, noisy):
        b.reset([np.random.default_rng(3)], [0])
    for k in range(15):
        for b in (quiet, pushed, noisy):
            b.step(np.zeros((1, 1)))
        if k < 9:  # the push starts at 0.2 s, the end of step 10
            assert pushed.x.tobytes() == quiet.x.tobytes()
    assert pushed.x[0, 1] > 0 and noisy.x.tobytes() == quiet.x.tobytes()
    assert noisy.measurement().y[0, 0] != noisy.x[0, 0] and not noisy.keeps_observation


def _scenarios_of_the_time_alone():
    """(batch type, scenario) of every plant whose batch takes the base's :meth:`PlantBatch.reference_rows`, for
    every scenario of it and every held-out perturbation of those (uavgym.perturbations)."""
    for spec in PLANTS:
        batch_type = resolve(spec.env).batch_type
        if batch_type.reference_rows is not PlantBatch.reference_rows:
            continue  # a reference of its own (per-copy parameters)
        for scenario in importlib.import_module(spec.scenarios).SCENARIOS.values():
            yield pytest.param(batch_type, scenario, id=f"{spec.name}-{scenario.name}")
            for name in perturbations.PERTURBATIONS:
                try:
                    perturbed = perturbations.perturb(scenario, name)
                except ValueError:  # fast-disturbance of a scenario without a disturbance
                    continue
                yield pytest.param(batch_type, perturbed, id=f"{spec.name}-{perturbed.name}")


@pytest.mark.parametrize(("batch_type", "scenario"), list(_scenarios_of_the_time_alone()))
def test_the_reference_table_is_the_reference_at_each_steps_time(batch_type, scenario):
    """The base's reference: the table of an episode's steps is, bit for bit, the scenario's reference evaluated
    at each step's time alone; a copy's reference is its step's row, and past the table the reference at t."""
    steps = np.arange(scenario.num_steps + 1)
    alone = np.stack([scenario.reference(np.array([k * scenario.control_period]))[0] for k in steps])
    batch = batch_type(scenario, 3)
    assert batch.reference_table.tobytes() == alone.tobytes()
    batch.step_count = np.array([scenario.num_steps, 0, 7])
    batch.t = batch.step_count * batch.dt
    assert batch.reference_rows(slice(None)).tobytes() == alone[batch.step_count].tobytes()
    assert batch.reference_rows(np.array([2, 0])).tobytes() == alone[[7, scenario.num_steps]].tobytes()
    batch.step_count[1] = scenario.num_steps + 5  # a step past the table
    batch.t = batch.step_count * batch.dt
    assert batch.reference_rows(slice(None)).tobytes() == scenario.reference(batch.t).tobytes()


def test_the_reference_table_stops_at_its_cap(monkeypatch):
    monkeypatch.setattr(batch_module, "REFERENCE_TABLE_MAX_STEPS", 4)
    spec = next(p for p in PLANTS if p.name == "slung_load")
    batch = resolve(spec.env).batch_type(importlib.import_module(spec.scenarios).SCENARIOS["track"], 2)
    assert batch.reference_table.shape[0] == 5
    batch.step_count = np.array([4, 9])
    batch.t = batch.step_count * batch.dt
    assert batch.reference_rows(slice(None)).tobytes() == batch.scenario.reference(batch.t).tobytes()
    assert batch.reference_rows(np.array([0])).tobytes() == batch.reference_table[[4]].tobytes()


_DIVERGING_AS_PYTHON = """
import importlib, sys, warnings
import numpy as np
sys.path.insert(0, {root!r})
from uavgym import kernels
from uavgym.control import resolve
from uavgym.manifest import PLANTS
assert not kernels.enabled()
warnings.simplefilter("error")  # a floating-point warning of numpy fails the run
for spec in PLANTS:
    if spec.name in {names!r}:
        batch = resolve(spec.env).batch_type(next(iter(importlib.import_module(spec.scenarios).SCENARIOS.values())), 2)
        batch.reset([np.random.default_rng(0), np.random.default_rng(1)], [0, 1])
        batch.x[:] = [[1e300], [1e200]]
        code = batch.step(np.tile(batch.input_center, (2, 1))).code
        assert (code > 0).all(), spec.name  # non-finite (1), or out of the envelope where the state stays finite
"""


def test_a_kernel_run_as_python_diverges_as_quietly_as_compiled():
    """run_kernel runs a kernel's Python source (UAVGYM_NUMBA=0, a fresh process) with numpy's floating-point
    warnings off, as a compiled kernel has none, and the kernels' ``libm`` gives NaN or inf where Python's math
    raises: a diverging copy of every plant gives inf and nan and ends its episode."""
    import os
    import pathlib
    import subprocess
    import sys

    root = str(pathlib.Path(__file__).resolve().parents[1])
    source = _DIVERGING_AS_PYTHON.format(root=root, names=tuple(spec.name for spec in PLANTS))
    subprocess.run([sys.executable, "-c", source], check=True, env=dict(os.environ, UAVGYM_NUMBA="0"), cwd=root)
