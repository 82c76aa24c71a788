"""The expert's one source (baselines.kernels_quadrotor_attitude.backstepping_act) against a numpy writing of its equations.

:func:`numpy_act` below writes the paper's laws (the class docstring of FiniteTimeBackstepping) in numpy from
the observer and command filter of baselines.observers and baselines.command_filter: the check that the
kernel computes those equations. The two agree to 1e-12, not bit for bit (numpy's SIMD ``tan`` and ``power``
and its fused-multiply-add ``matmul`` against the C library and left-to-right sums; see baselines/kernels_quadrotor_attitude.py).
Compared over whole rollouts on every scenario, and on a vector env whose copies are reset by mask, by
autoreset (``measurement.first``) and at different times.
"""

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401
from uavgym.control import Measurement
from baselines import quadrotor_attitude as qa
from baselines.command_filter import signed_power
from baselines.quadrotor_attitude import FiniteTimeBackstepping, LiteratureBackstepping, PrintedLawBackstepping
from uavgym import kernels
from uavgym.plants.quadrotor_attitude import euler_rate_matrix, euler_rate_matrix_inverse, gyroscopic_torque, mat_vec
from uavgym.rollout import rollout, rollout_batch
from uavgym.scenarios.quadrotor_attitude import SCENARIOS

pytestmark = pytest.mark.skipif(not kernels.enabled(), reason="numba kernels are off (UAVGYM_NUMBA=0 or no numba)")

ENV_ID = "uavgym/QuadrotorAttitude-v0"
CONTROLLERS = (FiniteTimeBackstepping, LiteratureBackstepping, PrintedLawBackstepping)
TOL = 1e-12


def numpy_act(c, m):
    """One ``act`` of controller ``c`` in numpy (observer, virtual law, command filter, control law and
    compensation signals of the FiniteTimeBackstepping docstring; ``c.law`` picks the printed laws)."""
    g, dt, J = c.gains, c.spec.dt, c.J
    attitude, omega = m.y[:, :3], m.y[:, 3:]
    start = c._restarts.take(m.first)
    W = euler_rate_matrix(attitude)
    WT = np.swapaxes(W, 1, 2)
    z1 = attitude - m.reference[:, 0]
    gyro = gyroscopic_torque(omega, J)
    if start.any():
        c.observer.start(start, J * omega)
        c.kappa1[start] = 0.0
        c.kappa2[start] = 0.0
    d_hat = c.observer.update(dt, J * omega, -gyro, m.last_input, ~start)
    gamma1 = z1 - c.kappa1
    if c.law == "expert":
        rhs = m.reference[:, 1] - g.d1 * z1 - g.m1 * signed_power(gamma1, 2 * g.p - 1)
    else:
        rhs = m.reference[:, 1] - g.m1 * signed_power(z1, g.p) - signed_power(gamma1, 2 * g.p - 1)
    alpha_d = mat_vec(euler_rate_matrix_inverse(attitude), rhs)
    if start.any():
        c.filter.start(start, alpha_d)
    alpha, alpha_dot = c.filter.step(dt, alpha_d)
    z2 = omega - alpha
    gamma2 = z2 - c.kappa2
    if c.law == "expert":
        feedback = g.d2 * z2 + g.m2 * signed_power(gamma2, 2 * g.p - 1)
    else:
        feedback = g.m2 * signed_power(gamma2, g.p) + signed_power(gamma2, 2 * g.p - 1)
    tau = gyro - d_hat + J * (alpha_dot - feedback - mat_vec(WT, z1))
    kappa1_dot = -g.d1 * c.kappa1 + mat_vec(W, alpha - alpha_d + c.kappa2) - g.l1 * np.sign(c.kappa1)
    kappa2_dot = -g.d2 * c.kappa2 - mat_vec(WT, c.kappa1) - g.l2 * np.sign(c.kappa2)
    c.kappa1 = c.kappa1 + dt * kappa1_dot
    c.kappa2 = c.kappa2 + dt * kappa2_dot
    return tau


def numpy_twin(cls):
    """``cls`` with :func:`numpy_act` as its ``act``."""
    return type(f"Numpy{cls.__name__}", (cls,), {"act": numpy_act})


def pair(cls, spec, num_envs=1):
    """The same controller twice: the kernel and the numpy writing of its equations."""
    return cls(spec, num_envs), numpy_twin(cls)(spec, num_envs)


def assert_close(a, b, what):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, what
    np.testing.assert_allclose(a, b, rtol=0, atol=TOL, err_msg=what)


def state(c):
    o, f = c.observer, c.filter
    return dict(
        h_hat=o.h_hat, integral=o.integral, estimate=o.estimate, innovation=o._innovation, rate=o._rate,
        x1=f.x1, x2=f.x2, kappa1=c.kappa1, kappa2=c.kappa2, fresh=c._restarts.pending,
    )


def assert_same_state(a, b, what):
    sa, sb = state(a), state(b)
    for key in sa:
        assert_close(sa[key], sb[key], f"{what}: {key}")


def fly_with_resets(env_id, scenario, make_pair, check, n=5, steps=120):
    """N copies on a vector env with 37-step episodes: autoresets (``first``), ``reset(mask)`` of some copies
    (twice in a row at steps 15 and 16, again at 50) and a ``reset()`` of all at 80. The compiled and numpy
    experts (``make_pair(spec, n)``) see the same measurements; ``check(compiled, reference, u, u_ref, k)``
    compares their inputs and states at every step. The numpy expert's input plus a kick flies the plant, so
    copies leave the reference and terminate now and then; returns how many copies started over."""
    envs = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", scenario=scenario,
                        max_episode_steps=37)
    spec = envs.unwrapped.control_spec
    compiled, reference = make_pair(spec, n)
    rng = np.random.default_rng(1)
    envs.reset(seed=11)
    firsts = 0
    for k in range(steps):
        if k in (15, 16, 50):
            mask = rng.uniform(size=n) < 0.5
            mask[k % n] = True
            compiled.reset(mask=mask)
            reference.reset(mask=mask)
        if k == 80:
            compiled.reset()
            reference.reset()
        m = envs.unwrapped.measurement
        firsts += int(np.count_nonzero(m.first))
        u_ref = reference.act(m)
        check(compiled, reference, compiled.act(m), u_ref, k)
        a = np.clip(spec.normalize(u_ref) + rng.normal(0.0, 0.3, u_ref.shape), -1, 1).astype(np.float32)
        envs.step(a)
    return firsts


@pytest.mark.parametrize("cls", CONTROLLERS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_rollout_matches_numpy(cls, scenario):
    """Full closed-loop rollouts: the compiled expert flies the same trajectory as the numpy one."""
    out = []
    for make in (cls, numpy_twin(cls)):
        env = gym.make(ENV_ID, scenario=scenario)
        out.append(rollout(env, make(env.unwrapped.control_spec, 1), seed=7))
    compiled, reference = out
    assert compiled["steps"] == reference["steps"] and compiled["termination"] == reference["termination"]
    assert compiled["steps"] > 100
    for key, value in reference.items():
        if isinstance(value, np.ndarray) and value.dtype.kind == "f":
            assert_close(compiled[key], value, f"{cls.__name__} on {scenario}: {key}")


@pytest.mark.parametrize("cls", CONTROLLERS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_batch_with_resets_matches_numpy(cls, scenario):
    """Autoresets, masked resets and a reset of all (:func:`fly_with_resets`): the compiled and numpy experts
    give the same inputs, disturbance estimates and internal states at every step."""
    def check(compiled, reference, u, u_ref, k):
        assert_close(u, u_ref, f"{cls.__name__} on {scenario}, step {k}: input")
        assert_close(compiled.disturbance_estimate, reference.disturbance_estimate, f"step {k}: d_hat")
        assert_same_state(compiled, reference, f"{cls.__name__} on {scenario}, step {k}")

    assert fly_with_resets(ENV_ID, scenario, lambda spec, n: pair(cls, spec, n), check) > 5


def test_zero_measurement_edge_cases_match_numpy():
    """Exact zeros (sign 0, 0 ** a), the saturation of the virtual law and its rate, and non-finite inputs."""
    spec = gym.make(ENV_ID).unwrapped.control_spec
    for cls in CONTROLLERS:
        n = 4
        compiled, reference = pair(cls, spec, n)
        y = np.zeros((n, 6))
        y[1, :3] = [0.8, -0.6, 0.3]  # large attitude error: the virtual law saturates
        y[2, 3:] = [2.0, -1.0, 0.5]
        y[3, 0] = np.nan
        ref = np.zeros((n, 3, 3))
        ref[:, 1] = 0.05
        for k in range(30):
            m = qa.Measurement(
                t=np.full(n, 0.01 * k), y=y, reference=ref, last_input=np.full((n, 3), 0.1),
                first=np.array([k == 0, False, k == 10, False]),
            )
            with np.errstate(all="ignore"):
                u_ref = reference.act(m)
            u = compiled.act(m)
            np.testing.assert_allclose(u, u_ref, rtol=0, atol=TOL, equal_nan=True, err_msg=f"{cls.__name__} {k}")
            y = y + 0.01


# ---------------------------------------------------------------- paper 001: ObserverBackstepping

from baselines import kernels_fixed_wing_attitude as kfw  # noqa: E402
from baselines.fixed_wing_attitude import ObserverBackstepping, SlowFaultObserverBackstepping, rbf_centres  # noqa: E402
from uavgym.plants.fixed_wing_attitude_model import g1  # noqa: E402
from uavgym.scenarios.fixed_wing_attitude import SCENARIOS as FW_SCENARIOS  # noqa: E402

FW_ID = "uavgym/FixedWingAttitude-v0"
FW_ROWS = {"chi1": kfw.CHI1, "chi2": kfw.CHI2, "s": kfw.FAULT, "eta1": kfw.ETA1, "eta2": kfw.ETA2, "d1": kfw.D1,
           "d2": kfw.D2, "xi1": kfw.XI1, "xi2": kfw.XI2, "delta": kfw.DELTA, "tau": kfw.TAU, "nn1_out": kfw.NN1,
           "nn2_out": kfw.NN2, "alpha": kfw.ALPHA, "y1": kfw.Y1, "y2": kfw.Y2, "gate": kfw.GATE}


class NumpyObserverBackstepping(ObserverBackstepping):
    """The equations of the ObserverBackstepping docstring in numpy, on whole batches, with their own state:
    ``np.linalg.solve`` for g1^-1, ``einsum`` products, the RBF networks as (N, 3, 25) arrays."""

    def __init__(self, spec, num_envs=1, **kwargs):
        super().__init__(spec, num_envs, **kwargs)
        shape = (num_envs, 3)
        self.v = {name: np.zeros(shape) for name in FW_ROWS}
        self.v["gate"] = np.ones(shape)
        self.w1, self.w2 = np.zeros(shape + (25,)), np.zeros(shape + (25,))

    def _basis(self, z1, z2):
        c = rbf_centres()
        return np.exp(-((z1[..., None] - c[:, 0]) ** 2 + (z2[..., None] - c[:, 1]) ** 2) / self.RBF_WIDTH**2)

    def _innovation(self, y1, gate):
        r = y1 - self.v["s"] - self.v["chi1"]
        side = np.sign(y1)
        return gate * r + (1.0 - gate) * np.maximum(side * r, 0.0) * side

    def _propagate(self, u, rows):
        v, dt, mdl = self.v, self.dt, self.model
        mv = lambda A, x: np.einsum("nij,nj->ni", A, x) if A.ndim == 3 else np.einsum("ij,nj->ni", A, x)  # noqa: E731
        y1, y2, gate, c1, c2 = v["y1"], v["y2"], v["gate"], v["chi1"], v["chi2"]
        eo1, eo2 = self._innovation(y1, gate), y2 - c2
        x1 = c1 + eo1
        phi = self._basis(c1, c2)
        nn1, nn2 = np.sum(self.w1 * phi, -1), np.sum(self.w2 * phi, -1)
        G1 = g1(c1)
        new = dict(
            chi1=c1 + dt * (self.RHO * c1 + mdl.f1(c1) + nn1 + v["d1"] + mv(G1, c2) + self.C1 * eo1),
            chi2=c2 + dt * (self.RHO * c2 + mdl.f2(c1, c2) + nn2 + v["d2"] + mv(self.g2, u) + self.C2 * eo2),
            s=v["s"] + dt * (self.kappa * gate * (y1 - v["s"] - c1) - v["s"] / self.FAULT_LEAK),
        )
        model1 = self.RHO * x1 + mdl.f1(x1) + nn1 + mv(g1(x1), y2)
        model2 = self.RHO * y2 + mdl.f2(x1, y2) + nn2 + mv(self.g2, u)
        new["eta1"] = v["eta1"] + dt * (-self.IOTA * v["eta1"] - self.IOTA * (self.IOTA * x1 + model1))
        new["eta2"] = v["eta2"] + dt * (-self.IOTA * v["eta2"] - self.IOTA * (self.IOTA * y2 + model2))
        if self.auxiliary:
            new["xi1"] = v["xi1"] + dt * (-self.TAU1 * v["xi1"] + mv(G1, v["xi2"]))
            new["xi2"] = v["xi2"] + dt * (-self.TAU2 * v["xi2"] + mv(self.g2, u - v["tau"]))
        r = rows[:, None]
        for name, value in new.items():
            v[name] = np.where(r, value, v[name])
        step = dt * self.GAMMA
        self.w1 = np.where(r[..., None], self.w1 + step * (phi * eo1[..., None] - self.RBF_LEAK * self.w1), self.w1)
        self.w2 = np.where(r[..., None], self.w2 + step * (phi * eo2[..., None] - self.RBF_LEAK * self.w2), self.w2)

    def act(self, m):
        v = self.v
        start = self._restarts.take(m.first)
        self._propagate(np.asarray(m.last_input, dtype=float), ~start)
        y1, y2 = m.y[:, :3], m.y[:, 3:6]
        gate = (np.abs(y1) < self.out_limit * (1.0 - 1e-9)).astype(float) if self.model.output_limit else np.ones_like(y1)
        rows = np.nonzero(start)[0]
        v["chi1"][rows], v["chi2"][rows] = y1[rows], y2[rows]
        v["eta1"][rows], v["eta2"][rows] = -self.IOTA * y1[rows], -self.IOTA * y2[rows]
        for name in ("s", "xi1", "xi2", "delta"):
            v[name][rows] = 0.0
        self.w1[rows] = self.w2[rows] = 0.0
        v["y1"], v["y2"], v["gate"] = y1.copy(), y2.copy(), gate
        mdl, c1, c2, ref = self.model, v["chi1"], v["chi2"], m.reference
        eo1, eo2 = self._innovation(y1, gate), y2 - c2
        v["d1"] = v["eta1"] + self.IOTA * (c1 + eo1)
        v["d2"] = v["eta2"] + self.IOTA * y2
        phi = self._basis(c1, c2)
        v["nn1_out"], v["nn2_out"] = np.sum(self.w1 * phi, -1), np.sum(self.w2 * phi, -1)
        F1 = self.RHO * c1 + mdl.f1(c1) + v["nn1_out"] + v["d1"]
        F2 = self.RHO * c2 + mdl.f2(c1, c2) + v["nn2_out"] + v["d2"]
        G1 = g1(c1)
        e1 = c1 - ref[:, 0] - v["xi1"]
        rhs = -F1 - self.KE1 * e1 + ref[:, 1] - self.TAU1 * v["xi1"] - self.C1 * eo1
        alpha_d = np.linalg.solve(G1, rhs[..., None])[..., 0]
        v["alpha"][rows] = alpha_d[rows]
        alpha = v["alpha"]
        alpha_dot = (alpha_d - alpha) / self.EPS_ALPHA
        v["alpha"] = alpha_d + (alpha - alpha_d) * np.exp(-self.dt / self.EPS_ALPHA)
        e2 = c2 - alpha - v["xi2"]
        u = (-F2 - self.KE2 * e2 - np.einsum("nji,nj->ni", G1, e1) + alpha_dot - self.TAU2 * v["xi2"]
             - self.C2 * eo2 - v["delta"] * np.tanh(e2 / self.EPS))
        v["tau"] = np.einsum("ij,nj->ni", self.g2_inv, u)
        v["delta"] = v["delta"] + self.dt * self.DELTA_GAIN * (e2 * np.tanh(e2 / self.EPS) - self.DELTA_LEAK * v["delta"])
        return v["tau"].copy()

    @property
    def attitude_estimate(self):
        return self.v["chi1"]

    @property
    def fault_estimate(self):
        return self.v["s"]

    @property
    def disturbance_estimate(self):
        return self.v["d2"] + self.v["nn2_out"]

    @property
    def d1_estimate(self):
        return self.v["d1"] + self.v["nn1_out"]


FW_VARIANTS = {
    "expert": {},
    "slow-fault": {"fault_gain": SlowFaultObserverBackstepping(gym.make(FW_ID).unwrapped.control_spec).kappa},
    "no-auxiliary": {"auxiliary": False},
}


FW_RECORD = ["attitude_estimate", "fault_estimate", "d1_estimate", "disturbance_estimate"]


def fw_rollout(env, controller):
    """One episode from seed 7 with the estimates ``uavgym reproduce 001`` records."""
    return rollout_batch(env, [controller], [[7]], record=[FW_RECORD])[0][0]


def assert_same_fw_state(compiled, reference, what):
    for name, row in FW_ROWS.items():
        assert_close(compiled.state[:, row], reference.v[name], f"{what}: {name}")
    assert_close(compiled.weights[:, 0], reference.w1, f"{what}: psi1")
    assert_close(compiled.weights[:, 1], reference.w2, f"{what}: psi2")
    assert_close(compiled._restarts.pending, reference._restarts.pending, f"{what}: fresh")


@pytest.mark.parametrize("variant", sorted(FW_VARIANTS))
@pytest.mark.parametrize("scenario", sorted(FW_SCENARIOS))
def test_fixed_wing_attitude_each_act_matches_numpy_along_an_episode(variant, scenario):
    """Every act of a whole episode of the numpy expert on every scenario: the compiled expert, started from the
    numpy expert's state before each act, gives its input and its new state to 1e-12."""
    kwargs = FW_VARIANTS[variant]
    env = gym.make(FW_ID, scenario=scenario)
    env.reset(seed=7)
    spec = env.unwrapped.control_spec
    compiled, reference = ObserverBackstepping(spec, 1, **kwargs), NumpyObserverBackstepping(spec, 1, **kwargs)
    for k in range(env.unwrapped.scenario.num_steps):
        for name, row in FW_ROWS.items():
            compiled.state[:, row] = reference.v[name]
        compiled.weights[:, 0], compiled.weights[:, 1] = reference.w1, reference.w2
        m = env.unwrapped.measurement
        u_ref = reference.act(m)
        assert_close(compiled.act(m), u_ref, f"{variant} on {scenario}, step {k}: input")
        assert_same_fw_state(compiled, reference, f"{variant} on {scenario}, step {k}")
        _, _, terminated, _, _ = env.step(np.clip(spec.normalize(u_ref[0]), -1, 1).astype(np.float32))
        assert not terminated


@pytest.mark.parametrize("variant", sorted(FW_VARIANTS))
@pytest.mark.parametrize("scenario", sorted(FW_SCENARIOS))
def test_fixed_wing_attitude_rollout_matches_numpy(variant, scenario):
    """Full closed-loop rollouts on every scenario: the compiled expert flies the numpy expert's trajectory with
    its estimates (the records ``uavgym reproduce 001`` reads). To 1e-7 of each recorded column's largest
    magnitude, not 1e-12: with kappa = 1 in severe turbulence the auxiliary system integrates a 300 N m command
    against the saturated moment and amplifies the last-bit differences of single acts (above) over the
    episode (measured: 3e-8 m in the lateral position, which crosses zero, of a state whose position reaches
    2 km, i.e. 1e-11 of the column's scale)."""
    kwargs = FW_VARIANTS[variant]
    out = []
    for cls in (ObserverBackstepping, NumpyObserverBackstepping):
        env = gym.make(FW_ID, scenario=scenario)
        out.append(fw_rollout(env, cls(env.unwrapped.control_spec, 1, **kwargs)))
    compiled, reference = out
    assert compiled["steps"] == reference["steps"] > 100 and compiled["termination"] == reference["termination"]
    for key, value in reference.items():
        if isinstance(value, np.ndarray) and value.dtype.kind == "f":
            scale = np.max(np.abs(value), axis=0) if value.ndim > 1 else np.max(np.abs(value), initial=0.0)
            excess = np.abs(compiled[key] - value) / np.maximum(1e-7 * scale, TOL)
            assert excess.max(initial=0.0) <= 1.0, f"{variant} on {scenario}: {key}, {excess.max():.3g} x the bound"


@pytest.mark.parametrize("variant", sorted(FW_VARIANTS))
@pytest.mark.parametrize("scenario", ["paper", "randomized"])
def test_fixed_wing_attitude_batch_with_resets_matches_numpy(variant, scenario):
    """Autoresets, masked resets and a reset of all (:func:`fly_with_resets`): inputs and every internal
    state agree at every step."""
    def check(compiled, reference, u, u_ref, k):
        assert_close(u, u_ref, f"{variant} on {scenario}, step {k}: input")
        assert_same_fw_state(compiled, reference, f"{variant} on {scenario}, step {k}")

    def make_pair(spec, n):
        gains = FW_VARIANTS[variant]
        return ObserverBackstepping(spec, n, **gains), NumpyObserverBackstepping(spec, n, **gains)

    assert fly_with_resets(FW_ID, scenario, make_pair, check) > 5


def test_fixed_wing_attitude_clipped_and_non_finite_readings_match_numpy():
    """Readings at the output limit (the one-sided innovation and the closed fault gate), exact zeros and a
    NaN reading, over 30 acts."""
    spec = gym.make(FW_ID).unwrapped.control_spec
    n = 4
    compiled, reference = ObserverBackstepping(spec, n), NumpyObserverBackstepping(spec, n)
    limit = np.asarray(spec.model.output_limit)
    y = np.zeros((n, 6))
    y[1, :3] = limit * [1.0, -1.0, 0.5]
    y[2, 3:] = [0.2, -0.1, 0.05]
    y[3, 0] = np.nan
    ref = np.zeros((n, 3, 3))
    ref[:, 0] = 0.05
    for k in range(30):
        m = Measurement(t=np.full(n, 0.01 * k), y=y, reference=ref, last_input=np.full((n, 3), 0.1),
                        first=np.array([k == 0, False, k == 10, False]))
        with np.errstate(all="ignore"):
            u_ref = reference.act(m)
            u = compiled.act(m)
        np.testing.assert_allclose(u, u_ref, rtol=0, atol=TOL, equal_nan=True, err_msg=f"act {k}")
        y = y + [0.001, -0.002, 0.0, 0.01, 0.0, -0.01]


# ---------------------------------------------------------------- paper 004: the energy anti-swing family

from baselines import slung_load as sl  # noqa: E402
from uavgym.plants import slung_load as sl_plant  # noqa: E402
from uavgym.scenarios.slung_load import SCENARIOS as SL_SCENARIOS  # noqa: E402

SL_ID = "uavgym/SlungLoad-v0"
SL_CONTROLLERS = {
    "paper": (sl.CFOAntiSwing, {}), "G3-zero": (sl.CFOAntiSwing, {"group": "G3", "observer_start": "zero"}),
    "eso": (sl.ESOAntiSwing, {}), "eso-zero": (sl.ESOAntiSwing, {"observer_start": "zero"}), "nf": (sl.NFAntiSwing, {}),
    "wa": (sl.WAAntiSwing, {}), "wdo": (sl.WDOAntiSwing, {}), "homogeneous": (sl.CFOAntiSwing, {"velocity_power": 2 * 0.9 / 1.9}),
}


def numpy_energy_act(c, m):
    """One ``act`` of an EnergyAntiSwing ``c`` in numpy: the observer classes' propagate / start / observe with
    the nominal model's rate from uavgym.plants.slung_load.derivatives (d = 0), d_hat = R(n)[:3] z3_hat from
    lagrange_form, the energy function and the law (49) of the baselines.slung_load docstring."""
    start = c._restarts.take(m.first)
    p, y, ref = c.model, m.y, m.reference
    if c.observer is not None:
        z1, z2 = y[:, :5], y[:, 5:]
        obs = c.observer
        if (~start).any():
            prev = c._previous
            if c.observer_kind == "eso":
                prev = np.concatenate([prev[:, :5], obs.z2_hat], axis=1)
            rate = sl_plant.derivatives(prev, m.last_input, np.zeros_like(m.last_input), p.quad_mass, p.load_mass,
                                        p.cable_length, p.gravity)[:, 5:]
            obs.propagate(c.dt, rate, ~start)
        if start.any():
            zero = c.observer_start == "zero"
            obs.start(start, np.zeros_like(z1) if zero else z1, np.zeros_like(z2) if zero else z2)
        z3 = obs.observe(z1, z2) if c.observer_kind == "cfo" else obs.observe(z1)
        R, _, _ = sl_plant.lagrange_form(y, p)
        c.disturbance_estimate = np.einsum("nij,nj->ni", R[:, :3], z3)
    c._previous = y.copy()
    e1, ev = y[:, :3] - ref[:, 0], y[:, 5:8] - ref[:, 1]
    rho = p.cable_length * (sl_plant.cable_direction(y[:, 3], y[:, 4]) + sl.E3)
    rho_dot = p.cable_length * np.einsum("nij,nj->ni", sl_plant.swing_jacobian(y[:, 3], y[:, 4]), y[:, 8:10])
    sq, s_l = c.energy_weights
    potential = p.load_mass * p.gravity * p.cable_length * (1.0 - np.cos(y[:, 3]) * np.cos(y[:, 4]))
    c.energy = (sq * 0.5 * p.quad_mass * np.sum(ev**2, axis=1)
                + s_l * (0.5 * p.load_mass * np.sum((ev + rho_dot) ** 2, axis=1) + potential))
    return (p.weight * sl.E3 + p.total_mass * ref[:, 2] - c.disturbance_estimate
            - c.kp * sl.sig(e1, c.r) - c.kd * sl.sig(ev, c.rv) + c.ks * rho + c.ksv * rho_dot)


def sl_pair(name, spec, n):
    cls, kwargs = SL_CONTROLLERS[name]
    return cls(spec, n, **kwargs), type(f"Numpy{cls.__name__}", (cls,), {"act": numpy_energy_act})(spec, n, **kwargs)


def sl_state(c):
    out = dict(d_hat=c.disturbance_estimate, energy=c.energy, previous=c._previous, fresh=c._restarts.pending)
    if c.observer is not None:
        out.update(z1_hat=c.observer.z1_hat, z2_hat=c.observer.z2_hat, estimate=c.observer.estimate, e1=c.observer._e1)
    if c.observer_kind == "cfo":
        out.update(z0=c.observer.z0, e2=c.observer._e2)
    return out


@pytest.mark.parametrize("name", sorted(SL_CONTROLLERS))
@pytest.mark.parametrize("scenario", sorted(SL_SCENARIOS))
def test_slung_load_rollout_matches_numpy(name, scenario):
    """Full closed-loop rollouts on every scenario: the compiled law and observer fly the numpy trajectory,
    with the estimate and the energy ``uavgym reproduce 004`` records."""
    out = []
    for c in sl_pair(name, gym.make(SL_ID).unwrapped.control_spec, 1):
        env = gym.make(SL_ID, scenario=scenario)
        out.append(rollout_batch(env, [c], [[7]], record=[["disturbance_estimate", "energy"]])[0][0])
    compiled, reference = out
    assert compiled["steps"] == reference["steps"] > 100 and compiled["termination"] == reference["termination"]
    for key, value in reference.items():
        if isinstance(value, np.ndarray) and value.dtype.kind == "f":
            assert_close(compiled[key], value, f"{name} on {scenario}: {key}")


@pytest.mark.parametrize("name", sorted(SL_CONTROLLERS))
def test_slung_load_batch_with_resets_matches_numpy(name):
    """Autoresets, masked resets and a reset of all (:func:`fly_with_resets`): the inputs and every internal
    state agree at every step."""
    def check(compiled, reference, u, u_ref, k):
        assert_close(u, u_ref, f"{name}, step {k}: input")
        sc, sr = sl_state(compiled), sl_state(reference)
        for key in sr:
            assert_close(sc[key], sr[key], f"{name}, step {k}: {key}")

    assert fly_with_resets(SL_ID, "randomized", lambda spec, n: sl_pair(name, spec, n), check) > 5


# ---------------------------------------------------------------- paper 002: PredictorUDE

from baselines import quadrotor_delay as qd  # noqa: E402
from uavgym.scenarios.quadrotor_delay import SCENARIOS as QD_SCENARIOS  # noqa: E402

QD_ID = "uavgym/QuadrotorDelay-v0"
QD_CONTROLLERS = (qd.PredictorUDE, qd.OriginalUDE)


def numpy_ude_act(c, m):
    """One ``act`` of a PredictorUDE ``c`` in numpy, from the class docstring: the DiscretePredictor's push /
    restart / predict, the UDE filter, the DelayLines of r and u_w, the law (8) and the physical input."""
    start = c._restarts.take(m.first)
    pos, vel = m.y[:, c.pos_idx], m.y[:, c.rate_idx]
    linear = np.asarray(m.last_input, dtype=float) - c.trim
    if c.thrust is not None:
        linear[:, c.thrust] = m.last_input[:, c.thrust] * c.tilt - c.trim[c.thrust]
    c.predictor.push(linear)
    rows = np.nonzero(start)[0]
    if rows.size:
        c.predictor.restart(rows, 0.0)
        c.chi[rows] = vel[rows] / c.b
        c.r_line.reset((), rows, pos[rows])
        c.uw_line.reset((), rows, 0.0)
    c.prediction = c.predictor.predict(np.stack([pos, vel], axis=2))
    r = m.reference[:, 0]
    q = vel / c.b
    c.u_w = -((q - c.chi) / c.Tf)
    c.r_line.feed(r)
    c.uw_line.feed(c.u_w)
    r_old, uw_old = c.r_line.value(m.t), c.uw_line.value(m.t)
    c.r_line.advance()
    c.uw_line.advance()
    wc = c.omega_c
    p = (wc**2 * pos + 2.0 * wc * vel - wc**2 * r_old) / c.b - uw_old
    c.chi = c.a * c.chi + (1.0 - c.a) * (q - c.Tf * p)
    v = -np.einsum("ci,nci->nc", c.F, c.prediction) + c.M * r + c.u_w
    return c._physical(v, m)


def qd_pair(cls, spec, n):
    return cls(spec, n), type(f"Numpy{cls.__name__}", (cls,), {"act": numpy_ude_act})(spec, n)


def qd_state(c):
    return dict(history=c.predictor.history, chi=c.chi, u_w=c.u_w, tilt=c.tilt, prediction=c.prediction,
                r_buffer=c.r_line.buffer, r_head=c.r_line.head, w_buffer=c.uw_line.buffer, w_head=c.uw_line.head,
                fresh=c._restarts.pending)


@pytest.mark.parametrize("cls", QD_CONTROLLERS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("scenario", sorted(QD_SCENARIOS))
def test_delay_rollout_matches_numpy(cls, scenario):
    """Full closed-loop rollouts on every scenario: the compiled predictor + UDE flies the numpy trajectory."""
    out = []
    for c in qd_pair(cls, gym.make(QD_ID, scenario=scenario).unwrapped.control_spec, 1):
        out.append(rollout(gym.make(QD_ID, scenario=scenario), c, seed=7))
    compiled, reference = out
    # the UDE without the predictor loses the vehicle on some scenarios (paper 002, Fig. 3), after ~1 s
    assert compiled["steps"] == reference["steps"] > 50 and compiled["termination"] == reference["termination"]
    for key, value in reference.items():
        if isinstance(value, np.ndarray) and value.dtype.kind == "f":
            assert_close(compiled[key], value, f"{cls.__name__} on {scenario}: {key}")


@pytest.mark.parametrize("cls", QD_CONTROLLERS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("scenario", ["randomized", "siso"])
def test_delay_batch_with_resets_matches_numpy(cls, scenario):
    """Autoresets, masked resets and a reset of all (:func:`fly_with_resets`): the inputs and every internal
    state (histories, delay lines, filter) agree at every step."""
    def check(compiled, reference, u, u_ref, k):
        assert_close(u, u_ref, f"{cls.__name__}, step {k}: input")
        sc, sr = qd_state(compiled), qd_state(reference)
        for key in sr:
            assert_close(sc[key], sr[key], f"{cls.__name__}, step {k}: {key}")

    assert fly_with_resets(QD_ID, scenario, lambda spec, n: qd_pair(cls, spec, n), check) > 5


# ---------------------------------------------------------------- paper 003: NPBSSM and its four rivals

from baselines import quadrotor_trajectory as q6  # noqa: E402
from baselines.quadrotor_trajectory.dual_loop import (  # noqa: E402
    MIN_VERTICAL_FRACTION, MAX_TILT_COMMAND, allocate_thrusts, attitude_from_virtual,
)
from uavgym.angles import wrap_angle  # noqa: E402
from uavgym.effects.saturation import saturate  # noqa: E402
from uavgym.plants.quadrotor_trajectory import gyroscopic_terms  # noqa: E402
from uavgym.scenarios.quadrotor_trajectory import SCENARIOS as TR_SCENARIOS  # noqa: E402

TR_ID = "uavgym/QuadrotorTrajectory-v0"
TR_CONTROLLERS = (q6.NPBSSM, q6.ITBSSM, q6.ABS, q6.EVBSSM, q6.CLBS)


def numpy_dual_loop_act(c, m):
    """One ``act`` of a DualLoopController ``c`` in numpy, the steps 1-5 of the baselines.quadrotor_trajectory.dual_loop
    docstring: the observer's ``update``, the channel laws' ``start`` / ``command`` / ``advance``, the envelope,
    attitude_from_virtual, the AttitudeCommandFilter's ``step``, the gyroscopic inversion and allocate_thrusts."""
    p, dt = c.model, c.spec.dt
    y, ref = m.y, m.reference
    start = c._restarts.take(m.first)
    d_hat = np.zeros((c.num_envs, 6))
    if c.observer is not None:
        d_hat = c.observer.update(dt, y, m.last_input, start, p)
    e_p, e_p_dot = y[:, 0:3] - ref[:, 0, 0:3], y[:, 6:9] - ref[:, 1, 0:3]
    c.position_law.start(start, e_p, e_p_dot)
    a_raw = c.position_law.command(dt, m.t, e_p, e_p_dot, ref[:, 2, 0:3], d_hat[:, 0:3])
    c.a_raw = a_raw
    center, half = 0.5 * (c.envelope[0] + c.envelope[1]), 0.5 * (c.envelope[1] - c.envelope[0])
    a = center + saturate(a_raw - center, half)
    c.position_law.advance(dt, np.abs(a_raw - center) > half)
    u = p.mass * a
    u[:, 2] = np.maximum(u[:, 2] + p.mass * p.gravity, MIN_VERTICAL_FRACTION * p.mass * p.gravity)
    psi_d = ref[:, 0, 3]
    phi_d, theta_d, _ = attitude_from_virtual(u, psi_d)
    tilt = saturate(np.stack([phi_d, theta_d], axis=1), MAX_TILT_COMMAND)
    U1 = u[:, 2] / (np.cos(tilt[:, 0]) * np.cos(tilt[:, 1]))
    f, f_dot, f_ddot = c.command_filter.step(dt, tilt, start)
    att_ref = np.concatenate([f, psi_d[:, None]], axis=1)
    att_ref_dot = np.concatenate([f_dot, ref[:, 1, 3:4]], axis=1)
    att_ref_ddot = np.concatenate([f_ddot, ref[:, 2, 3:4]], axis=1)
    c.last_attitude_command[:] = att_ref
    e_a = y[:, 3:6] - att_ref
    e_a[:, 2] = wrap_angle(e_a[:, 2])
    e_a_dot = y[:, 9:12] - att_ref_dot
    c.attitude_law.start(start, e_a, e_a_dot)
    alpha = c.attitude_law.command(dt, m.t, e_a, e_a_dot, att_ref_ddot, d_hat[:, 3:6])
    c.attitude_law.advance(dt, np.zeros(alpha.shape, dtype=bool))
    torque = p.J * (alpha - gyroscopic_terms(y[:, 9:12], p.J))
    return allocate_thrusts(np.concatenate([U1[:, None], torque], axis=1), p)


def tr_pair(cls, spec, n):
    return cls(spec, n), type(f"Numpy{cls.__name__}", (cls,), {"act": numpy_dual_loop_act})(spec, n)


def tr_state(c):
    out = dict(position=c.position_law.kernel_state(), attitude=c.attitude_law.kernel_state(),
               filter_c=c.command_filter.c, filter_c_dot=c.command_filter.c_dot,
               attitude_command=c.last_attitude_command, fresh=c._restarts.pending)
    if c.observer is not None:
        out.update(xi=c.observer.xi, estimate=c.observer.estimate, previous=c.observer._previous)
    return out


def assert_same_tr_state(compiled, reference, what):
    sc, sr = tr_state(compiled), tr_state(reference)
    for key in sr:
        assert_close(sc[key], sr[key], f"{what}: {key}")


@pytest.mark.parametrize("cls", TR_CONTROLLERS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("scenario", ["paper-nominal", "randomized"])
def test_6dof_each_act_matches_numpy_along_an_episode(cls, scenario):
    """Every act of a whole episode of the numpy controller (the saturating climb of ``paper-nominal``, the
    model mismatch of ``randomized``): the compiled one, started from
    the numpy one's state before each act, gives its thrusts and its new state to 1e-12."""
    env = gym.make(TR_ID, scenario=scenario)
    env.reset(seed=7)
    spec = env.unwrapped.control_spec
    compiled, reference = tr_pair(cls, spec, 1)
    for k in range(env.unwrapped.scenario.num_steps):
        for key, value in tr_state(reference).items():
            tr_state(compiled)[key][:] = value
        m = env.unwrapped.measurement
        u_ref = reference.act(m)
        what = f"{cls.__name__} on {scenario}, step {k}"
        assert_close(compiled.act(m), u_ref, f"{what}: thrusts")
        assert_same_tr_state(compiled, reference, what)
        _, _, terminated, _, _ = env.step(np.clip(spec.normalize(u_ref[0]), -1, 1).astype(np.float32))
        assert not terminated


@pytest.mark.parametrize("cls", TR_CONTROLLERS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("scenario", sorted(TR_SCENARIOS))
def test_6dof_rollout_matches_numpy(cls, scenario):
    """Full closed-loop rollouts on every scenario fly the numpy trajectory to 1e-12 (bit for bit, measured),
    but for ITBSSM on ``paper``: its fractional powers sig^a(s) of sliding variables that cross zero (infinite
    slope there) amplify the last-bit differences between numpy's SIMD ``power``/``tanh`` and the C library's
    that the kernel calls, and the runs part at step 2721 (of 4000) by 3e-8 m at most (measured)."""
    out = []
    for c in tr_pair(cls, gym.make(TR_ID).unwrapped.control_spec, 1):
        out.append(rollout(gym.make(TR_ID, scenario=scenario), c, seed=7))
    compiled, reference = out
    assert compiled["steps"] == reference["steps"] > 100 and compiled["termination"] == reference["termination"]
    exact = slice(0, 2500) if (cls.__name__, scenario) == ("ITBSSM", "paper") else slice(None)
    for key, value in reference.items():
        if isinstance(value, np.ndarray) and value.dtype.kind == "f":
            assert_close(compiled[key][exact], value[exact], f"{cls.__name__} on {scenario}: {key}")
    np.testing.assert_allclose(compiled["tracking_error"], reference["tracking_error"], rtol=0, atol=1e-6)


@pytest.mark.parametrize("cls", TR_CONTROLLERS, ids=lambda c: c.__name__)
def test_6dof_batch_with_resets_matches_numpy(cls):
    """Autoresets, masked resets and a reset of all (:func:`fly_with_resets`): the thrusts and every internal
    state (laws, filter, observer) agree at every step."""
    def check(compiled, reference, u, u_ref, k):
        assert_close(u, u_ref, f"{cls.__name__}, step {k}: thrusts")
        assert_close(compiled.disturbance_estimate, reference.disturbance_estimate, f"step {k}: d_hat")
        assert_same_tr_state(compiled, reference, f"{cls.__name__}, step {k}")

    assert fly_with_resets(TR_ID, "randomized", lambda spec, n: tr_pair(cls, spec, n), check) > 5


def test_6dof_exact_zeros_saturation_and_non_finite_readings_match_numpy():
    """Exact zeros (sign 0, 0 ** a: hover on the reference), the acceleration envelope and tilt clip (a far
    reference), thrust desaturation, and a NaN reading, over 30 acts of each controller."""
    spec = gym.make(TR_ID).unwrapped.control_spec
    n = 4
    y = np.zeros((n, 12))
    y[1, :3] = [8.0, -6.0, -5.0]  # far from the reference: the envelope and the tilt clip act
    y[2, 3:6], y[2, 9:12] = [0.3, -0.2, 3.0], [2.0, -1.0, 4.0]  # large attitude error: the mixer desaturates
    y[3, 4] = np.nan
    ref = np.zeros((n, 3, 4))
    for cls in TR_CONTROLLERS:
        compiled, reference = tr_pair(cls, spec, n)
        yk = y.copy()
        for k in range(30):
            m = Measurement(t=np.full(n, 0.005 * k), y=yk, reference=ref, last_input=np.full((n, 4), 4.9),
                            first=np.array([k == 0, False, k == 10, False]))
            with np.errstate(all="ignore"):
                u_ref = reference.act(m)
                u = compiled.act(m)
            np.testing.assert_allclose(u, u_ref, rtol=0, atol=TOL, equal_nan=True, err_msg=f"{cls.__name__} {k}")
            yk = yk + [0.0, 0.0, 0.0, 0.001, -0.002, 0.0, 0.0, 0.0, 0.0, 0.01, 0.0, -0.01]


# ---------------------------------------------------------------- every expert: the Python source is what runs


def fly_seed_7(env, controller):
    """One episode from seed 7."""
    return rollout(env, controller, seed=7)


def sl_rollout(env, controller):
    """One episode from seed 7 with the slung-load expert's estimate and the energy recorded."""
    return rollout_batch(env, [controller], [[7]], record=[["disturbance_estimate", "energy"]])[0][0]


PYTHON_SOURCE_CASES = [
    (ENV_ID, "paper-step", FiniteTimeBackstepping, fly_seed_7, ("applied_input",)),
    (FW_ID, "paper", ObserverBackstepping, fw_rollout,
     ("applied_input", "attitude_estimate", "fault_estimate", "d1_estimate", "estimate")),
    (SL_ID, "paper", sl.CFOAntiSwing, sl_rollout, ("applied_input", "estimate", "energy")),
    (QD_ID, "flight", qd.PredictorUDE, fly_seed_7, ("applied_input",)),
    *[(TR_ID, "paper", cls, fly_seed_7, ("applied_input", "tracking_error", "estimate")) for cls in TR_CONTROLLERS],
]
"""Each compiled expert: its env, a scenario, its class, how to fly an episode, what to compare."""


@pytest.mark.parametrize("env_id, scenario, cls, fly, keys", PYTHON_SOURCE_CASES,
                         ids=[f"{case[0].split('/')[1]}-{case[2].__name__}" for case in PYTHON_SOURCE_CASES])
def test_the_python_source_of_each_expert_kernel_is_what_runs_without_numba(env_id, scenario, cls, fly, keys):
    """``use_kernel = False`` (what UAVGYM_NUMBA=0 runs) flies the compiled expert's trajectory."""
    out = []
    for use_kernel in (True, False):
        env = gym.make(env_id, scenario=scenario)
        controller = cls(env.unwrapped.control_spec, 1)
        controller.use_kernel = use_kernel
        out.append(fly(env, controller))
    assert out[0]["steps"] == out[1]["steps"] > 100 and "applied_input" in out[1]
    for key in keys:
        if key in out[1]:  # the 6-DOF rivals have no disturbance estimate
            assert_close(out[0][key], out[1][key], key)
