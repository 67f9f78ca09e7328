"""Fixtures of the export tests: a planned OP3 walk, and a short measured AF10 walk (MuJoCo)."""

import pytest

from bipedlab.lipm.pattern import plan_walk


@pytest.fixture(scope="session")
def op3_pattern():
    return plan_walk("op3", distance=0.5)


@pytest.fixture(scope="session")
def af10_walk():
    """A short AF10 walk in MuJoCo: (pattern, report); skips without the sim extra."""
    pytest.importorskip("mujoco", reason="the sim extra (mujoco) is not installed")
    from bipedlab.sim import simulate_walk

    pattern = plan_walk("af10", distance=0.3)
    return pattern, simulate_walk(pattern, settle_time=0.3, hold_time=0.3)
