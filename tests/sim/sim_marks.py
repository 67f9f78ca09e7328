"""Skip marks of the MuJoCo tests (a module of its own: ``conftest`` is not importable by name)."""

import pytest

from bipedlab.errors import ModelNotFoundError
from bipedlab.lipm.robot_model import BUILTIN_MODELS, find_model_file


def scene(name: str):
    """The scene file of built-in robot ``name`` on this machine, or None."""
    try:
        return find_model_file(name)
    except ModelNotFoundError:  # a bad $BIPEDLAB_*_XML: skip as when absent
        return None


def op3_scene():
    """The OP3 scene on this machine, or None."""
    return scene("op3")


def absent(name: str) -> str:
    spec = BUILTIN_MODELS[name]
    return (
        f"the {spec.title} model is absent: put it at {spec.dev_path.as_posix()} (relative to "
        f"the repository root) or set ${spec.env_var}"
    )


requires_op3 = pytest.mark.skipif(op3_scene() is None, reason=absent("op3"))
requires_t1 = pytest.mark.skipif(scene("t1") is None, reason=absent("t1"))


def profiled(name: str):
    """Built-in robot ``name`` with its profile's planned gait."""
    from bipedlab.lipm.profile import robot_profile
    from bipedlab.lipm.robots import get_robot

    robot = get_robot(name)
    return robot_profile(robot).with_gait(robot)
