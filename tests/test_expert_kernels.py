"""The expert's one source (baselines.kernels.backstepping_act) against a numpy writing of its equations.

:func:`numpy_act` below writes the paper's laws (the class docstring of FiniteTimeBackstepping) in numpy from
the observer and command filter of baselines.observers and baselines.command_filter: the check that the
kernel computes those equations. The two agree to 1e-12, not bit for bit (numpy's SIMD ``tan`` and ``power``
and its fused-multiply-add ``matmul`` against the C library and left-to-right sums; see baselines/kernels.py).
Compared over whole rollouts on every scenario, and on a vector env whose copies are reset by mask, by
autoreset (``measurement.first``) and at different times.
"""

import gymnasium as gym
import numpy as np
import pytest

import uavgym  # noqa: F401
from baselines import quadrotor_attitude as qa
from baselines.command_filter import signed_power
from baselines.quadrotor_attitude import FiniteTimeBackstepping, LiteratureBackstepping, PrintedLawBackstepping
from uavgym import kernels
from uavgym.plants.quadrotor_attitude import euler_rate_matrix, euler_rate_matrix_inverse, gyroscopic_torque, mat_vec
from uavgym.rollout import rollout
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


def test_the_python_source_of_the_kernel_is_what_runs_without_numba():
    """``use_kernel = False`` (what UAVGYM_NUMBA=0 runs) flies the compiled expert's trajectory."""
    out = []
    for use_kernel in (True, False):
        env = gym.make(ENV_ID, scenario="paper-step")
        controller = FiniteTimeBackstepping(env.unwrapped.control_spec, 1)
        controller.use_kernel = use_kernel
        out.append(rollout(env, controller, seed=7))
    assert out[0]["steps"] == out[1]["steps"] > 100
    assert_close(out[0]["applied_input"], out[1]["applied_input"], "applied_input")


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
    """N copies on a vector env with short episodes: autoresets (``first``), ``reset(mask)`` of some copies,
    a repeated start, and a second ``reset()`` of all; the compiled and numpy experts see the same
    measurements and give the same inputs and internal states at every step."""
    n, steps = 5, 120
    envs = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", scenario=scenario,
                        max_episode_steps=37)
    spec = envs.unwrapped.control_spec
    compiled, reference = pair(cls, spec, n)
    rng = np.random.default_rng(1)
    envs.reset(seed=11)
    firsts = masked = 0
    for k in range(steps):
        if k in (15, 16, 50):  # some copies restart from outside (twice in a row at 15 and 16)
            mask = rng.uniform(size=n) < 0.5
            mask[k % n] = True
            compiled.reset(mask=mask)
            reference.reset(mask=mask)
            masked += 1
        if k == 80:
            compiled.reset()
            reference.reset()
        m = envs.unwrapped.measurement
        firsts += int(np.count_nonzero(m.first))
        u_ref = reference.act(m)
        u = compiled.act(m)
        assert_close(u, u_ref, f"{cls.__name__} on {scenario}, step {k}: input")
        assert_close(compiled.disturbance_estimate, reference.disturbance_estimate, f"step {k}: d_hat")
        assert_same_state(compiled, reference, f"{cls.__name__} on {scenario}, step {k}")
        # fly the numpy expert's input plus a kick, so copies leave the reference and terminate now and then
        a = np.clip(spec.normalize(u_ref) + rng.normal(0.0, 0.3, u_ref.shape), -1, 1).astype(np.float32)
        envs.step(a)
    assert firsts > n and masked == 3  # autoresets did happen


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
