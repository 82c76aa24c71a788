"""A cached kernel goes stale with any source it may call, not only its own file (uavgym.kernels)."""

from __future__ import annotations

import pytest

from uavgym import kernels

pytestmark = pytest.mark.skipif(not kernels.enabled(), reason="kernels are off")


def test_every_kernel_is_cached_under_the_stamp_of_every_source():
    from baselines import kernels_slung_load
    from uavgym.kernels import quadrotor_trajectory, quadrotor_attitude, quadrotor_delay, scalar, slung_load

    stamp = kernels._sources_stamp()
    paths = {path for path, _, _ in stamp}
    assert any(p.endswith("uavgym/plants/fixed_wing_attitude_model.py") for p in paths)
    assert any(p.endswith("baselines/slung_load.py") for p in paths) and len(paths) > 50
    rk4s = (quadrotor_attitude.rk4, quadrotor_trajectory.rk4, quadrotor_delay.rk4, slung_load.rk4)  # make_rk4's closures
    for kernel in (scalar.clip, quadrotor_attitude.derivatives, kernels_slung_load.energy_anti_swing_act, *rk4s):
        locator = kernel._cache._impl.locator
        assert type(locator).__name__.startswith("EverySource") and locator.get_source_stamp() == stamp
