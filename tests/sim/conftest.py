"""Fixtures of the MuJoCo tests (``slow`` full-distance walks: see tests/conftest.py)."""

import pytest

from bipedlab.errors import OptionalDependencyError
from bipedlab.lipm.robot_model import require_mujoco

try:  # through bipedlab, which picks the offscreen GL backend before MuJoCo's first import
    require_mujoco()
except OptionalDependencyError:
    pytest.skip("the sim extra (mujoco) is not installed", allow_module_level=True)

from sim_marks import absent, scene  # noqa: E402

from bipedlab.lipm.robots import get_robot  # noqa: E402
from bipedlab.sim.models import load_sim_model  # noqa: E402


@pytest.fixture(scope="session")
def af10_sim():
    return load_sim_model(get_robot("af10"))


@pytest.fixture(scope="session")
def op3_sim():
    if scene("op3") is None:
        pytest.skip(absent("op3"))
    return load_sim_model(get_robot("op3"))


@pytest.fixture(scope="session")
def t1_sim():
    if scene("t1") is None:
        pytest.skip(absent("t1"))
    return load_sim_model(get_robot("t1"))
