"""Each effect's arithmetic is written once (an elementwise function of its module in uavgym.effects): its numpy
state's value and the kernels' per-copy value (the same function compiled for one entry) agree bit for bit."""

import numpy as np

from uavgym.effects.disturbances import (
    SinusoidalDisturbance, SinusoidalDisturbanceState, StepDisturbance, StepDisturbanceState,
)
from uavgym.effects.faults import ErfSensorFault, ErfSensorFaultState
from uavgym.effects.turbulence import DiscreteGust, DiscreteGustState
from uavgym.kernels import fixed_wing_attitude as fw_kernel
from uavgym.kernels import quadrotor_attitude as attitude_kernel

N = 64
T = np.linspace(-1.0, 14.0, N)  # before, through and after each effect's onset


def _reset(state, seed0=0):
    state.reset([np.random.default_rng(seed0 + i) for i in range(N)], range(N))
    return state


def test_the_fixed_wing_forcing_is_the_gust_sinusoid_and_step_states():
    """:func:`effects_at` (gust, d2's sinusoids and steps) against the states' values."""
    gust = _reset(DiscreteGustState(DiscreteGust(amplitude_scale=(0.5, 1.5), start_range=(1.0, 5.0),
                                                 random_sign=True), N))
    sine = SinusoidalDisturbance((0.3, 0.2, 0.1), (1.0, 2.0, 0.5), (0.0, 1.0, 2.0), amplitude_scale=(0.5, 1.5),
                                 random_phase=True)
    sines = [_reset(SinusoidalDisturbanceState(sine, N), seed0) for seed0 in (0, N)]
    steps = _reset(StepDisturbanceState(StepDisturbance((0.3, -0.2, 0.1), time=(2.0, 7.0, 12.0)), N))
    wind = np.array([0.5, -0.25, 1.0])
    sine_params = np.stack([s.params for s in sines], 1)
    args = (wind, gust.params, gust.spec.duration, sine_params, steps.params, steps.time.astype(float), True)
    E = np.empty((N, fw_kernel.FORCING_SIZE))
    for i in range(N):
        fw_kernel.effects_at(T[i], E[i], i, args)
    assert E[:, :3].tobytes() == (wind + gust.value(T)).tobytes()
    assert E[:, 3:].tobytes() == ((0.0 + sines[0].value(T)) + sines[1].value(T) + steps.value(T)).tobytes()
    assert np.ptp(gust.value(T)) > 0 and np.ptp(steps.value(T)) > 0


def test_the_fixed_wing_fault_is_the_fault_state():
    """The erf fault as the kernel compiles it (what :func:`observe` writes into the truth) against the state's value."""
    fault = _reset(ErfSensorFaultState(ErfSensorFault(amplitude_scale=(0.5, 2.0), random_sign=True, start=3.0), N))
    compiled = np.array([[fw_kernel.faults.erf_fault(fault.params[i, k], fault.rate[k], fault.spec.start, T[i])
                          for k in range(3)] for i in range(N)])
    assert compiled.tobytes() == fault.value(T).tobytes()
    assert np.count_nonzero(compiled) == 3 * np.count_nonzero(T > 3.0)


def test_the_attitude_disturbance_is_the_sinusoid_and_step_states():
    sine = _reset(SinusoidalDisturbanceState(SinusoidalDisturbance((0.5, 0.3, 0.4), (1.0, 0.5, 0.8), (0.0, 1.5, 0.0),
                                                                   frequency_scale=(0.5, 1.5)), N))
    steps = _reset(StepDisturbanceState(StepDisturbance((0.1, -0.2, 0.3), time=5.0), N))
    compiled = np.array([attitude_kernel.disturbance(sine.params, True, steps.params, steps.time, True, i, T[i])
                         for i in range(N)])
    assert compiled.tobytes() == (sine.value(T) + steps.value(T)).tobytes()


def test_per_copy_compiles_a_modules_own_functions_once():
    """:func:`uavgym.kernels.per_copy`: the module's own functions (not what it imports, not its cached
    constants), each the same source compiled for one copy; one namespace per module."""
    from uavgym import kernels
    from uavgym.effects import disturbances

    compiled = kernels.per_copy(disturbances)
    assert kernels.per_copy(disturbances) is compiled
    if not kernels.enabled():
        assert compiled is disturbances
        return
    assert kernels.python_of(compiled.sinusoid) is disturbances.sinusoid
    assert not hasattr(compiled, "dataclass") and not hasattr(compiled, "SinusoidalDisturbance")
    assert compiled.sinusoid(0.3, 2.0, 0.5, 1.25) == disturbances.sinusoid(0.3, 2.0, 0.5, 1.25)
