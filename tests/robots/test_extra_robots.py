"""Public humanoid models a user brings, read from ``$BIPEDLAB_EXTRA_ROBOTS`` (a folder: every
``*.xml`` and ``*.urdf`` in it); skipped when it is not set. They are not part of the project
(their licences vary): point the variable at local copies, e.g. MuJoCo Menagerie's scenes.

Each model is either read (two legs of six joints, a sole, servos, a mass; the general IK meets FK;
it stands 3 s in MuJoCo) or refused in one line naming why (a 5-joint leg, a file MuJoCo cannot
load)."""

import os
from pathlib import Path

import pytest

from bipedlab.errors import ModelNotFoundError, OptionalDependencyError
from bipedlab.lipm.robot_model import require_mujoco

try:
    require_mujoco()
except OptionalDependencyError:
    pytest.skip("reading model files needs the sim extra (mujoco)", allow_module_level=True)

from robot_checks import hold_standing, ik_round_trip, stood  # noqa: E402

from bipedlab.lipm.robots import Robot  # noqa: E402
from bipedlab.sim.models import load_sim_model  # noqa: E402

ENV = "BIPEDLAB_EXTRA_ROBOTS"
FOLDER = os.environ.get(ENV, "")
FILES = (
    sorted(p for p in Path(FOLDER).expanduser().iterdir() if p.suffix in (".xml", ".urdf"))
    if FOLDER and Path(FOLDER).expanduser().is_dir()
    else []
)
pytestmark = pytest.mark.skipif(
    not FILES, reason=f"${ENV} names no folder of robot models (MJCF/URDF): nothing to check"
)
REFUSALS = (
    "hinge joints",  # a leg of other than six joints
    "cannot load",  # a file MuJoCo itself cannot compile (an asset missing)
)


def _read(path):
    try:
        return Robot.from_mjcf(path), ""
    except ModelNotFoundError as exc:
        return None, str(exc)


@pytest.mark.parametrize("path", FILES or [None], ids=lambda p: p.name if p else "none")
def test_read_or_refused_in_one_line(path):
    robot, refusal = _read(path)
    if robot is None:
        assert "\n" not in refusal and any(r in refusal for r in REFUSALS), refusal
        return
    assert len(robot.chains) == 2 and all(len(c.joint_names) == 6 for c in robot.chains)
    assert robot.foot_length > 0 and robot.foot_width > 0
    assert robot.mass > 0 and len(robot.servos) == 12
    assert all(s.kind == "position" and s.kp > 0 for s in robot.servos)
    position, angle, _ = ik_round_trip(robot, n=100)
    assert position < 1e-9 and angle < 1e-9


@pytest.mark.parametrize("path", FILES or [None], ids=lambda p: p.name if p else "none")
def test_stands_in_mujoco(path):
    robot, refusal = _read(path)
    if robot is None:
        pytest.skip(f"refused: {refusal}")
    result = hold_standing(load_sim_model(robot), 3.0)
    assert stood(result), result


def _walkable(path):
    robot, refusal = _read(path)
    if robot is None:
        pytest.skip(f"refused: {refusal}")
    return robot, load_sim_model(robot)


@pytest.mark.parametrize("path", FILES or [None], ids=lambda p: p.name if p else "none")
@pytest.mark.parametrize(
    ("speed", "seconds", "at_least"),
    [(0.2, 3.0, 0.0), pytest.param(0.3, 10.0, 0.25, marks=pytest.mark.slow)],
)
def test_walks_on_command_with_no_setting_of_its_own(path, speed, seconds, at_least):
    """The issue's target: a 0.3 m/s command for 10 s, >= 0.25 m/s, no fall, stops standing (the
    short form: 3 s at 0.2 m/s without a fall)."""
    from bipedlab.sim.command_walk import constant_command, simulate_command_walk

    robot, sim = _walkable(path)
    r = simulate_command_walk(robot, constant_command(speed, 0.0, 0.0, seconds), sim)
    assert not r.fell, f"fell at {r.fall_time} s: {r.fall_reason}"
    assert r.standing_at_end
    assert r.segments[0].mean_velocity[0] >= at_least


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES or [None], ids=lambda p: p.name if p else "none")
@pytest.mark.parametrize(("distance", "turn"), [(2.0, 0.0), (1.5, 90.0)])
def test_a_planned_walk_with_feedback_stops_standing(path, distance, turn):
    """The issue's target: a planned 2 m walk with feedback, and one turning 90 deg, no fall,
    stopped standing."""
    import math

    from bipedlab.lipm.pattern import plan_walk
    from bipedlab.lipm.profile import robot_profile
    from bipedlab.sim import simulate_walk

    robot, sim = _walkable(path)
    profile = robot_profile(robot)
    walker = profile.with_gait(robot)
    pattern = plan_walk(walker, distance=distance, turn=math.radians(turn))
    r = simulate_walk(pattern, walker, sim, feedback=True, profile=profile)
    assert not r.fell, f"fell at {r.fall_time} s: {r.fall_reason}"
    assert r.standing_at_end
