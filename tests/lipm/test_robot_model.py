"""Robots read from their model files, the general leg IK, and the derived gait."""

import numpy as np
import pytest

from bipedlab.errors import (
    ModelNotFoundError,
    OptionalDependencyError,
    UnreachableError,
)
from bipedlab.lipm.robot_model import BUILTIN_MODELS, find_model_file, require_mujoco

try:
    require_mujoco()
except OptionalDependencyError:
    pytest.skip("reading model files needs the sim extra (mujoco)", allow_module_level=True)

from bipedlab.lipm.kinematics import LEFT, RIGHT, leg_fk, solve_leg_ik  # noqa: E402
from bipedlab.lipm.leg_ik import chain_fk  # noqa: E402
from bipedlab.lipm.robots import Robot, get_robot  # noqa: E402


def _scene(name):
    try:
        return find_model_file(name)
    except ModelNotFoundError:
        return None


def _absent(name):
    spec = BUILTIN_MODELS[name]
    return (
        f"the {spec.title} model is absent: put it at {spec.dev_path.as_posix()} or set "
        f"${spec.env_var}"
    )


requires_op3 = pytest.mark.skipif(_scene("op3") is None, reason=_absent("op3"))
requires_t1 = pytest.mark.skipif(_scene("t1") is None, reason=_absent("t1"))
ROBOTS = ["af10", pytest.param("op3", marks=requires_op3), pytest.param("t1", marks=requires_t1)]


@requires_op3
def test_op3_read_from_its_mjcf_matches_the_numbers_once_typed_in():
    """Regression: the OP3 description bipedlab used to hard-code, now read from op3.xml."""
    r = get_robot("op3")
    assert r.closed_form and r.roles == (
        "hip_yaw",
        "hip_roll",
        "hip_pitch",
        "knee",
        "ankle_pitch",
        "ankle_roll",
    )
    assert r.thigh == pytest.approx(0.11015, abs=1e-9)
    assert r.shank == pytest.approx(0.110, abs=1e-9)
    assert r.ankle_height == pytest.approx(0.0305, abs=1e-9)
    np.testing.assert_allclose(r.hip_yaw_origin, (0.0, 0.035, 0.0), atol=1e-9)
    np.testing.assert_allclose(r.hip_offset, (0.0001, 0.0, -0.0285), atol=1e-9)
    assert (r.foot_length, r.foot_width) == pytest.approx((0.127, 0.078), abs=1e-9)
    np.testing.assert_allclose(r.sole_center, (-0.0001, 0.0125), atol=1e-9)
    assert r.mass == pytest.approx(3.147, abs=1e-3)
    old_axes = (
        (0, 0, -1),
        (-1, 0, 0),
        (0, 1, 0),
        (0, 1, 0),
        (0, -1, 0),
        (1, 0, 0),
        (0, 0, -1),
        (-1, 0, 0),
        (0, -1, 0),
        (0, -1, 0),
        (0, 1, 0),
        (1, 0, 0),
    )
    np.testing.assert_allclose(r.joint_axes, old_axes, atol=1e-12)
    assert r.joint_names[:6] == (
        "l_hip_yaw",
        "l_hip_roll",
        "l_hip_pitch",
        "l_knee",
        "l_ank_pitch",
        "l_ank_roll",
    )
    # op3.xml has no joint ranges: the canonical soft limits in the MJCF's signs, as before
    np.testing.assert_allclose(r.joint_lower[:6], (-1.2, -0.6, -1.9, 0.0, -1.3, -0.6))
    np.testing.assert_allclose(r.joint_upper[6:], (1.2, 0.6, 1.9, 0.0, 1.3, 0.6))
    lim = r.limits
    assert (
        lim.max_length,
        lim.max_backward,
        lim.min_width,
        lim.max_width,
        lim.max_turn,
    ) == pytest.approx((0.12, 0.04, 0.06, 0.12, 0.3))
    g = r.gait  # the gait validated in MuJoCo, now derived by the rules
    assert (
        g.step_length,
        g.step_width,
        g.single_support,
        g.double_support,
        g.step_height,
    ) == pytest.approx((0.08, 0.07, 0.30, 0.05, 0.03))
    assert g.com_height == pytest.approx(0.235, abs=2e-3)
    assert {s.kind for s in r.servos} == {"position"}
    assert r.servos[0].kp == pytest.approx(21.1) and r.servos[0].torque_limit == pytest.approx(5.0)


@requires_t1
def test_t1_detected_legs_need_the_general_ik():
    r = get_robot("t1")
    assert not r.closed_form
    assert r.roles == ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")
    assert r.joint_names[:3] == ("Left_Hip_Pitch", "Left_Hip_Roll", "Left_Hip_Yaw")
    assert r.base_body == "Trunk" and r.mass == pytest.approx(31.6, abs=0.1)
    assert r.hip_width == pytest.approx(0.212, abs=1e-9)
    assert (r.foot_length, r.foot_width) == pytest.approx((0.223, 0.10), abs=1e-9)
    assert r.joint_lower[3] == 0.0 and r.joint_upper[3] == pytest.approx(2.34)  # model's ranges
    assert r.servos[3].kp == 75 and r.servos[3].torque_limit == 60  # joint actuatorfrcrange
    assert 0.55 < r.standing_com_height < 0.62  # keyframe "home"
    assert r.leg_length == pytest.approx(0.512, abs=2e-3)


@requires_t1
def test_leg_joints_can_be_named_and_wrong_names_are_errors():
    path = _scene("t1")
    auto = get_robot("t1")
    named = Robot.from_mjcf(path, leg_joints=(auto.joint_names[:6], auto.joint_names[6:]))
    assert named.joint_names == auto.joint_names
    with pytest.raises(ModelNotFoundError, match="no joint named"):
        Robot.from_mjcf(path, leg_joints=(("nope",) * 6, auto.joint_names[6:]))


def test_bad_model_files_are_model_errors(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(ModelNotFoundError, match="cannot load"):
        get_robot(bad)
    with pytest.raises(ModelNotFoundError, match="does not exist"):
        get_robot(tmp_path / "missing.urdf")
    box = tmp_path / "box.xml"
    box.write_text(
        '<mujoco><worldbody><body><freejoint/><geom size=".1 .1 .1" type="box"/></body>'
        "</worldbody></mujoco>"
    )
    with pytest.raises(ModelNotFoundError, match="two feet"):
        get_robot(box)


def _reachable_targets(robot, side, n, rng):
    """Sole poses from random joint angles within 60 % of the limits around the stance."""
    lo = np.asarray(robot.joint_lower[:6] if side == LEFT else robot.joint_lower[6:])
    hi = np.asarray(robot.joint_upper[:6] if side == LEFT else robot.joint_upper[6:])
    q = rng.uniform(0.3 * lo, 0.3 * hi, (n, 6))
    knee = robot.role_index("knee")
    q[:, knee] = np.where(hi[knee] > 0, 1, -1) * rng.uniform(
        0.3, 1.4, n
    )  # bent, away from straight
    return leg_fk(robot, side, q)


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("side", [LEFT, RIGHT])
def test_fk_of_ik_reaches_random_targets_to_1e9(name, side):
    robot = get_robot(name)
    pos, rot = _reachable_targets(robot, side, 300, np.random.default_rng(5))
    q = solve_leg_ik(robot, side, pos, rot, check_limits=False)
    p2, r2 = leg_fk(robot, side, q)
    assert np.abs(p2 - pos).max() < 1e-9
    assert np.abs(r2 - rot).max() < 1e-9


@pytest.mark.parametrize("name", ROBOTS)
def test_unreachable_targets_are_typed_errors(name):
    robot = get_robot(name)
    chain = robot.chains[0]
    far = np.array([chain.sole[0], chain.sole[1], chain.sole[2] - 0.2 * robot.leg_length])
    with pytest.raises(UnreachableError, match="out of reach"):
        solve_leg_ik(robot, LEFT, far, check_limits=False)


@pytest.mark.parametrize("name", ROBOTS)
def test_chain_jacobian_matches_finite_differences(name):
    robot = get_robot(name)
    rng = np.random.default_rng(2)
    for chain in robot.chains:
        q = rng.uniform(-0.5, 0.5, (4, 6))
        _, rot, jac = chain_fk(chain, q, jacobian=True)
        h = 1e-6
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            (pp, rp), (pm, rm) = chain_fk(chain, q + dq), chain_fk(chain, q - dq)
            np.testing.assert_allclose((pp - pm) / (2 * h), jac[:, :3, i], atol=1e-8)
            # angular velocity: vee of dR/dq R^T
            w = np.einsum("nij,nkj->nik", (rp - rm) / (2 * h), rot)
            omega = np.stack([w[:, 2, 1], w[:, 0, 2], w[:, 1, 0]], -1)
            np.testing.assert_allclose(omega, jac[:, 3:, i], atol=1e-8)


@requires_op3
def test_closed_form_and_newton_agree_on_the_op3():
    """The OP3 fits the closed form; the Newton solver on its exact chain finds the same angles."""
    from bipedlab.lipm.leg_ik import solve_chain_ik

    robot = get_robot("op3")
    pos, rot = _reachable_targets(robot, LEFT, 50, np.random.default_rng(9))
    closed = solve_leg_ik(robot, LEFT, pos, rot, check_limits=False)
    newton, res = solve_chain_ik(robot.chains[0], pos, rot, closed + 0.05)
    assert res.max() < 1e-10
    np.testing.assert_allclose(newton, closed, atol=1e-9)


@pytest.mark.parametrize(
    "name", [pytest.param("op3", marks=requires_op3), pytest.param("t1", marks=requires_t1)]
)
def test_urdf_round_trip_puts_the_feet_where_the_model_does(name, tmp_path):
    import mujoco

    robot = get_robot(name)
    path = tmp_path / f"{name}.urdf"
    robot.to_urdf(path)
    model = mujoco.MjModel.from_xml_path(str(path))  # MuJoCo's URDF loader, root fixed at 0
    data = mujoco.MjData(model)
    q = np.random.default_rng(4).uniform(-0.4, 0.4, 12)
    for name_j, angle in zip(robot.joint_names, q):
        data.qpos[model.jnt_qposadr[model.joint(name_j).id]] = angle
    mujoco.mj_kinematics(model, data)
    for leg, side in ((0, LEFT), (1, RIGHT)):
        chain = robot.chains[leg]
        foot = model.body(chain.joint_names[5] + "_link").id
        rot = data.xmat[foot].reshape(3, 3)
        sole = data.xpos[foot] + rot @ (np.asarray(chain.sole) - chain.anchor_array[5])
        pos, want = leg_fk(robot, side, q[6 * leg : 6 * leg + 6])
        np.testing.assert_allclose(sole, pos, atol=1e-12)
        np.testing.assert_allclose(rot, want, atol=1e-12)


@pytest.mark.parametrize(
    "name", [pytest.param("op3", marks=requires_op3), pytest.param("t1", marks=requires_t1)]
)
def test_derived_gait_follows_its_rules_and_plans(name):
    import math

    from bipedlab.lipm.pattern import plan_walk
    from bipedlab.lipm.robots import (
        DOUBLE_SUPPORT_RATIO,
        PENDULUM_FACTOR,
        STEP_LENGTH_RATIO,
        STEP_WIDTH_RATIO,
    )

    robot = get_robot(name)
    g = robot.gait
    width = min(robot.hip_width, STEP_WIDTH_RATIO * robot.leg_length)
    assert g.step_width == pytest.approx(round(width / 0.005) * 0.005)
    # The ankle's CoP reach: its torque limit over the weight, against the sole's longer half.
    ankle = robot.servos[robot.role_index("ankle_pitch")].torque_limit
    half_sole = 0.5 * robot.foot_length + abs(robot.sole_center[0])
    reach = min(1.0, ankle / (robot.mass * 9.81 * half_sole))
    assert g.double_support == pytest.approx(
        DOUBLE_SUPPORT_RATIO * g.single_support / reach, abs=0.005
    )
    assert g.step_length == pytest.approx(STEP_LENGTH_RATIO * robot.leg_length, abs=0.0025)
    assert g.single_support >= PENDULUM_FACTOR * math.sqrt(robot.leg_length / 9.81) - 0.005
    assert robot.min_com_height < g.com_height < robot.straight_leg_com_height
    pattern = plan_walk(robot, distance=1.0)  # the defaults plan without tuning
    assert pattern.footprints().path_length == pytest.approx(1.0, abs=1e-6)
