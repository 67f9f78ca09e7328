"""Robots bipedlab has never seen, generated with every maker's conventions: what ``Robot.from_mjcf``
reads against what was built, the general IK against FK, standing in MuJoCo, URDF, refusals."""

import dataclasses
import math
import os

import numpy as np
import pytest

from bipedlab.errors import ModelNotFoundError, OptionalDependencyError, UnreachableError
from bipedlab.lipm.robot_model import require_mujoco

try:
    require_mujoco()
except OptionalDependencyError:
    pytest.skip("reading model files needs the sim extra (mujoco)", allow_module_level=True)

import humanoid_generator as hg  # noqa: E402
import mujoco  # noqa: E402
from robot_checks import chain_solvers_agree, hold_standing, ik_round_trip, stood  # noqa: E402

from bipedlab.lipm.kinematics import LEFT, solve_leg_ik  # noqa: E402
from bipedlab.lipm.robots import Robot  # noqa: E402
from bipedlab.lipm.servos import SAG_ANGLE, STIFFNESS_FLOOR, WEAK_ANGLE  # noqa: E402
from bipedlab.sim.models import load_sim_model  # noqa: E402

VARIETY = {h.name: h for h in hg.variety()}


def read(path, **kwargs):
    """``Robot.from_mjcf``, a refusal failing the test (the suite's hook would report a
    ModelNotFoundError as a skip: right for an absent shared model, wrong here)."""
    try:
        return Robot.from_mjcf(path, **kwargs)
    except ModelNotFoundError as exc:
        pytest.fail(f"refused: {exc}")


@pytest.fixture(scope="session")
def generated(tmp_path_factory):
    """name -> (Humanoid, its MJCF file, the Robot read from it)."""
    folder = tmp_path_factory.mktemp("generated")
    out = {}
    for name, h in VARIETY.items():
        path = folder / f"{name}.xml"
        path.write_text(hg.mjcf(h))
        out[name] = (h, path, read(path))
    return out


@pytest.mark.parametrize("name", VARIETY)
def test_the_reader_finds_what_was_built(generated, name):
    h, _, robot = generated[name]
    assert robot.mass == pytest.approx(h.mass, rel=1e-9)
    assert robot.roles == h.roles
    assert robot.joint_names == h.joint_names
    assert robot.closed_form == h.closed_form
    assert robot.hip_width == pytest.approx(h.hip_width, abs=1e-9)
    assert robot.thigh == pytest.approx(h.thigh, abs=1e-9)
    assert robot.shank == pytest.approx(h.shank, abs=1e-9)
    assert robot.ankle_height == pytest.approx(h.ankle_height, abs=1e-8)
    length, width, cx, cy = h.expected_sole
    tol = 1e-6 if h.foot == "mesh" else 1e-8  # MuJoCo stores mesh vertices in float32
    assert (robot.foot_length, robot.foot_width) == pytest.approx((length, width), abs=tol)
    np.testing.assert_allclose(robot.sole_center, (cx, cy), atol=tol)
    tilt = math.degrees(math.acos(robot.chains[0].sole_rotation[2][2]))
    assert tilt == pytest.approx(h.sole_tilt_deg, abs=1e-6)
    n_geoms = {"box": 1, "mesh": 1, "capsules": 2, "cylinders": 2, "spheres": 4}[h.foot]
    for contacts in robot.foot_contacts:
        assert len(contacts) == n_geoms
        assert all(c.endswith("(pair)") == (h.contacts == "pair") for c in contacts)
    for leg, chain in enumerate(robot.chains):  # every axis as built, either leg
        side = 1 if leg == 0 else -1
        np.testing.assert_allclose(chain.axis_array, h.axes(side), atol=1e-9)


@pytest.mark.parametrize("name", VARIETY)
def test_servos_are_the_models_or_derived_by_the_documented_rule(generated, name):
    h, _, robot = generated[name]
    sources = {s.source for s in robot.servos}
    expected = "model" if h.actuators == "position" else "derived"
    assert sources == {expected}
    for servo in robot.servos:
        assert servo.kind == "position"
        assert servo.torque_limit == pytest.approx(h.torque_limit, rel=1e-9)  # gear x ctrlrange
        if expected == "derived":
            assert servo.kv > 0 and servo.note
        else:
            assert servo.kp == pytest.approx(5.0 * h.mass * 9.81 * h.leg)
    if h.actuators == "weak":  # kp 1 under loads of newton metres: off by more than WEAK_ANGLE
        knee = robot.servos[robot.role_index("knee")]
        assert knee.note.startswith("position servo kp 1 too weak")
        assert float(knee.note.split("needs ")[1].split(" rad")[0]) > WEAK_ANGLE
        assert all(
            s.note.startswith(("position servo kp 1 too weak", "with the set"))
            for s in robot.servos
        )


def test_the_derived_knee_stiffness_follows_its_rule(generated):
    """kp = tau_load / SAG_ANGLE with tau_load the knee's torque holding m g on one sole corner,
    checked against the lever arm computed here from the stance's joint positions."""
    from bipedlab.lipm.leg_ik import chain_transforms

    h, _, robot = generated["heavy_motor"]
    q = np.asarray(robot.standing_joints[:6])
    chain = robot.chains[0]
    rots, trans = chain_transforms(chain, q[None])
    k = robot.role_index("knee")
    axis = rots[0, k] @ chain.axis_array[k]
    anchor = rots[0, k] @ chain.anchor_array[k] + trans[0, k]
    x0, x1 = (
        robot.sole_center[0] - robot.foot_length / 2,
        robot.sole_center[0] + robot.foot_length / 2,
    )
    worst = 0.0
    for dx in (x0, x1):
        for dy in (-robot.foot_width / 2, robot.foot_width / 2):
            corner = np.asarray(chain.sole) + np.array([dx, robot.sole_center[1] + dy, 0.0])
            point = rots[0, 6] @ corner + trans[0, 6]
            lever = np.cross(axis, [0.0, 0.0, 1.0]) @ (point - anchor)  # (w x z) . r = w . (r x z)
            worst = max(worst, abs(lever) * h.mass * 9.81)
    knee = robot.servos[k]
    floor = STIFFNESS_FLOOR * h.mass * 9.81 * robot.leg_length
    assert knee.kp == pytest.approx(max(worst / SAG_ANGLE, floor), rel=1e-6)


@pytest.mark.parametrize("name", VARIETY)
def test_general_ik_meets_fk_on_random_reachable_poses(generated, name):
    _, _, robot = generated[name]
    position, angle, joints = ik_round_trip(robot)
    assert position < 1e-9 and angle < 1e-9
    assert joints < 1e-7  # the same branch as the angles the poses came from


@pytest.mark.parametrize("name", VARIETY)
def test_the_compiled_control_ik_is_the_python_one(generated, name):
    pytest.importorskip("heyoka")
    if os.environ.get("BIPEDLAB_BACKEND", "").strip().lower() == "scipy":
        pytest.skip("BIPEDLAB_BACKEND=scipy switches heyoka off")
    joints, residual = chain_solvers_agree(generated[name][2])
    assert joints < 1e-10 and residual < 1e-12


@pytest.mark.parametrize("name", ["tilted45_pairs", "apollo_like"])
def test_unreachable_targets_are_reported(generated, name):
    _, _, robot = generated[name]
    chain = robot.chains[0]
    for target in (
        [chain.sole[0], chain.sole[1], chain.sole[2] - 0.2 * robot.leg_length],
        [np.nan, 0.0, 0.0],
        [3.0, 3.0, 3.0],
    ):
        with pytest.raises(UnreachableError, match="out of reach"):
            solve_leg_ik(robot, LEFT, target, check_limits=False)


@pytest.mark.parametrize("name", VARIETY)
def test_standing_pose_is_the_keyframe_when_it_stands_else_derived(generated, name):
    h, _, robot = generated[name]
    assert robot.standing_pose == ("keyframe stand" if h.keyframe == "stand" else "derived")
    assert len(robot.standing_joints) == 12
    if robot.standing_pose == "derived":
        assert robot.standing_com_height == pytest.approx(robot.gait.com_height)


@pytest.mark.parametrize("name", VARIETY)
def test_it_stands_in_mujoco(generated, name):
    """Dropped onto its soles from the standing pose, held there 3 s by the servos as simulated."""
    _, _, robot = generated[name]
    sim = load_sim_model(robot)
    assert tuple(s.source for s in sim.servos) == tuple(s.source for s in robot.servos)
    np.testing.assert_allclose(sim.leg_kp, [s.kp for s in robot.servos])
    np.testing.assert_allclose(
        np.abs(sim.torque_limits()).max(1), [s.torque_limit for s in robot.servos]
    )
    result = hold_standing(sim, 3.0)
    assert stood(result), result


def test_a_profile_replaces_the_servos(generated):
    _, _, robot = generated["heavy_motor"]
    stiff = tuple(dataclasses.replace(s, kp=2 * s.kp, source="profile") for s in robot.servos)
    sim = load_sim_model(dataclasses.replace(robot, servos=stiff))
    np.testing.assert_allclose(sim.leg_kp, [s.kp for s in stiff])
    assert load_sim_model(robot).leg_kp[0] == pytest.approx(robot.servos[0].kp)  # not shared


@pytest.mark.parametrize("actuators", ["motor", "position"])
def test_bipedlabs_pd_is_integrated_implicitly_on_an_euler_model(tmp_path, actuators):
    """A model on MuJoCo's Euler integrator whose leg servos bipedlab writes (its derived PD) is
    simulated with implicitfast, and stands; one whose servos are its own keeps its integrator."""
    h = hg.Humanoid(f"euler_{actuators}", mass=30.0, leg=0.6, actuators=actuators)
    path = tmp_path / f"{h.name}.xml"
    path.write_text(hg.mjcf(h).replace('integrator="implicitfast"', 'integrator="Euler"'))
    robot = read(path)
    sim = load_sim_model(robot)
    derived = actuators == "motor"
    assert {s.source for s in robot.servos} == {"derived" if derived else "model"}
    expected = (
        mujoco.mjtIntegrator.mjINT_IMPLICITFAST if derived else mujoco.mjtIntegrator.mjINT_EULER
    )
    assert sim.model.opt.integrator == expected
    assert stood(hold_standing(sim, 3.0))


def test_a_bare_robot_gets_a_floor(tmp_path):
    h = hg.Humanoid("bare", mass=20.0, leg=0.5, floor=False, keyframe="none")
    path = tmp_path / "bare.xml"
    path.write_text(hg.mjcf(h))
    robot = read(path)  # without a floor: the geoms with collision flags
    sim = load_sim_model(robot)
    assert sim.model.geom(sim.floor_geom).name == "bipedlab_floor"
    assert stood(hold_standing(sim, 2.0))


def test_a_urdf_robot_gets_a_free_base_a_floor_and_pd(generated, tmp_path):
    h, path, robot = generated["kid_box"]
    model = mujoco.MjModel.from_xml_path(str(path))
    urdf = tmp_path / "kid.urdf"
    urdf.write_text(hg.urdf_of(model, h.torque_limit))
    urdf_robot = read(urdf)
    assert urdf_robot.mass == pytest.approx(h.mass, rel=1e-9)
    for attr in ("hip_width", "thigh", "shank", "ankle_height", "foot_length", "foot_width"):
        assert getattr(urdf_robot, attr) == pytest.approx(getattr(robot, attr), abs=1e-9), attr
    assert {s.source for s in urdf_robot.servos} == {"derived"}
    np.testing.assert_allclose(
        [s.torque_limit for s in urdf_robot.servos], h.torque_limit
    )  # effort
    sim = load_sim_model(urdf_robot)
    free = sim.model.jnt_type[sim.model.body_jntadr[sim.torso_body]]
    assert free == mujoco.mjtJoint.mjJNT_FREE and sim.model.nu == 12
    assert stood(hold_standing(sim, 2.0))


def _written(tmp_path, h):
    path = tmp_path / f"{h.name}.xml"
    path.write_text(hg.mjcf(h))
    return path


def _edited(tmp_path, h, old, new):
    text = hg.mjcf(h)
    assert old in text
    path = tmp_path / f"{h.name}.xml"
    path.write_text(text.replace(old, new))
    return path


def test_legs_that_cannot_walk_are_refused_in_one_line(tmp_path):
    h = hg.Humanoid("five", mass=20.0, leg=0.5, keyframe="none")
    joint = '<joint name="l_ankle_roll"'
    text = hg.mjcf(h)
    start = text.index(joint)
    text = text[:start] + text[text.index("/>", start) + 2 :]
    start = text.index('<position name="l_ankle_roll_act"')
    five = tmp_path / "five.xml"
    five.write_text(text[:start] + text[text.index("/>", start) + 2 :])
    with pytest.raises(ModelNotFoundError, match="left leg has 5 hinge joints") as err:
        Robot.from_mjcf(five)
    assert "\n" not in str(err.value)
    # the knee on the hip pitch axis: six joints whose axes span five directions
    text = hg.mjcf(h)
    for side in "lr":
        text = text.replace(
            f'<body name="{side}_shank" pos="0 0 {-h.thigh_drop:.10g}">',
            f'<body name="{side}_shank" pos="0 0 0">',
        )
    knee = tmp_path / "knee_on_hip.xml"
    knee.write_text(text)
    with pytest.raises(ModelNotFoundError, match="fewer than six directions"):
        Robot.from_mjcf(knee)
    # a knee axis 70 deg from the pelvis' y (a hip tilted 70 deg is one tilted 20 deg the other
    # way round: yaw and roll trade roles, and it reads)
    text = hg.mjcf(h)
    text = text.replace(
        '<joint name="l_knee" pos="0 0 0" axis="0 1 0"',
        '<joint name="l_knee" pos="0 0 0" axis="0 0.342 0.94"',
    )
    text = text.replace(
        '<joint name="r_knee" pos="0 0 0" axis="-0 1 -0"',
        '<joint name="r_knee" pos="0 0 0" axis="0 0.342 -0.94"',
    )
    path = tmp_path / "knee70.xml"
    path.write_text(text)
    with pytest.raises(ModelNotFoundError, match="a knee axis within 60 deg"):
        Robot.from_mjcf(path)
    tilted = read(_written(tmp_path, dataclasses.replace(h, name="tilted70", hip_tilt_deg=70.0)))
    assert tilted.roles[:2] == ("hip_roll", "hip_yaw")


def test_a_foot_that_cannot_touch_the_floor_is_refused(tmp_path):
    h = hg.Humanoid("floating_feet", mass=20.0, leg=0.5, contacts="pair")
    path = _edited(
        tmp_path, h, '<pair geom1="floor" geom2="l_sole"', '<pair geom1="trunk" geom2="l_sole"'
    )
    with pytest.raises(ModelNotFoundError, match="'l_foot' has no geom that can touch the floor"):
        Robot.from_mjcf(path)


def test_reading_is_fast(generated):
    """Well under a second for a mesh-free model (the compiled model is cached per file)."""
    import time

    _, path, _ = generated["apollo_like"]
    start = time.perf_counter()
    read(path)
    assert time.perf_counter() - start < 0.5


@pytest.mark.parametrize("name", VARIETY)
def test_a_sole_heading_is_measured_along_the_sole_whatever_the_foot_frame(generated, name):
    """The standing robot turned by a yaw: both soles head that way (a foot body's own x axis may
    point sideways: the tilted45 robot's is turned 90 degrees)."""
    from bipedlab.sim.sensing import Sensors

    _, _, robot = generated[name]
    sim = load_sim_model(robot)
    data = mujoco.MjData(sim.model)
    data.qpos[:] = sim.standing_qpos
    turn = 0.7
    base = sim.model.jnt_qposadr[sim.model.body_jntadr[sim.torso_body]]
    q0 = data.qpos[base + 3 : base + 7].copy()
    spin = np.array([math.cos(turn / 2), 0.0, 0.0, math.sin(turn / 2)])
    mujoco.mju_mulQuat(data.qpos[base + 3 : base + 7], spin, q0)
    mujoco.mj_forward(sim.model, data)
    sensed = Sensors(sim).read(data, 0.0)
    np.testing.assert_allclose(sensed.feet_yaw, [turn, turn], atol=1e-6)
