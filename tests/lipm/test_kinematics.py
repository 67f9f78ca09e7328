"""Leg kinematics: the paper's sagittal IK (eqs. 5-8), the 6-DOF IK and FK, the OP3 MJCF mapping."""

import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bipedlab.errors import UnreachableError
from bipedlab.lipm.kinematics import (
    LEFT,
    RIGHT,
    leg_fk,
    leg_points,
    rot_x,
    rot_y,
    rot_z,
    sagittal_leg_ik,
    solve_leg_ik,
    walk_ik,
)
from bipedlab.lipm.robots import get_robot


def _op3_xml() -> Path:
    """op3.xml beside $BIPEDLAB_OP3_XML (a scene.xml), else in ../shared next to the repository."""
    env = os.environ.get("BIPEDLAB_OP3_XML")
    if env:
        return Path(env).with_name("op3.xml")
    return Path(__file__).resolve().parents[3] / "shared" / "models" / "robotis_op3" / "op3.xml"


OP3_XML = _op3_xml()


def test_sagittal_ik_is_eq_5_for_equal_links_and_satisfies_eqs_3_and_8():
    l1 = 0.14
    dx, dz = np.array([0.05, -0.03, 0.0]), np.array([0.22, 0.2, 0.25])
    sol = sagittal_leg_ik(dx, dz, l1, l1)
    d = np.hypot(dx, dz)
    assert np.allclose(sol.shank_angle, np.arccos(d / (2 * l1)) + np.arctan(dx / dz), atol=1e-14)
    assert np.allclose(sol.thigh_angle, -np.arccos(d / (2 * l1)) + np.arctan(dx / dz), atol=1e-14)
    # eq. 3: shank then thigh reach the hip
    assert np.allclose(l1 * np.sin(sol.shank_angle) + l1 * np.sin(sol.thigh_angle), dx, atol=1e-15)
    assert np.allclose(l1 * np.cos(sol.shank_angle) + l1 * np.cos(sol.thigh_angle), dz, atol=1e-15)
    assert np.allclose(sol.ankle + sol.knee + sol.hip, 0.0, atol=1e-15)  # eqs. 7-8


def test_sagittal_ik_with_unequal_links_and_out_of_reach():
    sol = sagittal_leg_ik(0.04, 0.2, 0.11015, 0.11)
    assert 0.11 * math.sin(sol.shank_angle) + 0.11015 * math.sin(sol.thigh_angle) == pytest.approx(
        0.04
    )
    assert 0.11 * math.cos(sol.shank_angle) + 0.11015 * math.cos(sol.thigh_angle) == pytest.approx(
        0.2
    )
    with pytest.raises(UnreachableError, match="outside the leg"):
        sagittal_leg_ik(0.2, 0.2, 0.11, 0.11)


def _random_reachable_poses(robot, side, n, rng):
    """Sole poses in a box below the hip with small roll and pitch, kept where the leg reaches."""
    hip_y = side * robot.hip_yaw_origin[1]
    pos = np.column_stack(
        [
            rng.uniform(-0.08, 0.08, n),
            hip_y + rng.uniform(-0.05, 0.05, n),
            -robot.pelvis_to_sole + rng.uniform(0.03, 0.09, n),
        ]
    )
    rot = (
        rot_z(rng.uniform(-0.5, 0.5, n))
        @ rot_x(rng.uniform(-0.2, 0.2, n))
        @ rot_y(rng.uniform(-0.3, 0.3, n))
    )
    return pos, rot


@pytest.mark.parametrize("name", ["af10", "op3"])
@pytest.mark.parametrize("side", [LEFT, RIGHT])
def test_fk_of_ik_reproduces_random_reachable_sole_poses(name, side):
    robot = get_robot(name)
    pos, rot = _random_reachable_poses(robot, side, 3000, np.random.default_rng(7))
    q = solve_leg_ik(robot, side, pos, rot, check_limits=False)
    p2, r2 = leg_fk(robot, side, q)
    assert np.max(np.abs(p2 - pos)) < 1e-9
    assert np.max(np.abs(r2 - rot)) < 1e-9


@pytest.mark.parametrize("name", ["af10", "op3"])
@pytest.mark.parametrize("side", [LEFT, RIGHT])
def test_ik_of_fk_recovers_random_joint_angles_within_limits(name, side):
    robot = get_robot(name)
    cols = slice(0, 6) if side == LEFT else slice(6, 12)
    lo, hi = np.array(robot.joint_lower[cols]), np.array(robot.joint_upper[cols])
    rng = np.random.default_rng(11)
    q = rng.uniform(lo, hi, (20000, 6))
    canonical = q * robot.joint_signs[cols]
    # The solved branch: knee bent (away from the straight-knee singularity), hip above the ankle
    # in the sole frame, |hip roll| < pi/2 (always, within the limits).
    keep = canonical[:, 3] > 0.05
    pts = leg_points(robot, side, q)
    _, r_foot = leg_fk(robot, side, q)
    keep &= np.einsum("nj,nj->n", pts[:, 1] - pts[:, 3], r_foot[:, :, 2]) > 0.02
    q = q[keep]
    assert len(q) > 5000
    p, r = leg_fk(robot, side, q)
    q2 = solve_leg_ik(robot, side, p, r)
    assert np.max(np.abs(q2 - q)) < 1e-9


@settings(max_examples=60, deadline=None, database=None)
@given(
    x=st.floats(-0.07, 0.07),
    y=st.floats(-0.04, 0.04),
    lift=st.floats(0.02, 0.08),
    yaw=st.floats(-0.6, 0.6),
)
def test_ik_round_trip_for_level_soles_hypothesis(x, y, lift, yaw):
    robot = get_robot("op3")
    target = np.array([x, robot.hip_yaw_origin[1] + y, -robot.pelvis_to_sole + lift])
    q = solve_leg_ik(robot, LEFT, target, foot_yaw=yaw, check_limits=False)
    p, r = leg_fk(robot, LEFT, q)
    assert np.allclose(p, target, atol=1e-12)
    assert np.allclose(r, rot_z(yaw), atol=1e-12)


def test_unreachable_targets_name_the_step_and_time():
    robot = get_robot("af10")
    pos = np.array([[0.0, 0.025, -0.3], [0.0, 0.025, -0.5]])
    with pytest.raises(UnreachableError, match=r"out of reach.* at step 7, t = 1\.250 s"):
        solve_leg_ik(robot, LEFT, pos, steps=[6, 7], times=[1.24, 1.25])


def test_joint_limits_are_enforced():
    robot = get_robot("af10")
    # a sole yawed by 1.5 rad needs the hip yaw beyond its 1.2 rad limit
    with pytest.raises(UnreachableError, match="l_hip_yaw"):
        solve_leg_ik(robot, LEFT, [0.0, 0.025, -0.3], foot_yaw=1.5)


def test_walk_ik_is_level_pelvis_world_frame():
    robot = get_robot("op3")
    pelvis = np.array([[1.0, 2.0, 0.23]])
    yaw = np.array([0.4])
    c, s = math.cos(0.4), math.sin(0.4)
    left = np.array([[1.0 - s * 0.035, 2.0 + c * 0.035, 0.0, 0.4]])
    right = np.array([[1.0 + s * 0.035, 2.0 - c * 0.035, 0.0, 0.4]])
    q = walk_ik(robot, pelvis, yaw, left, right)
    # straight ahead, mirror-symmetric legs: MJCF signs make the left and right pitch angles opposite
    assert np.allclose(
        q[0, :6] * robot.joint_signs[:6], q[0, 6:] * robot.joint_signs[6:], atol=1e-12
    )
    assert np.allclose(q[0, [0, 1, 5]], 0.0, atol=1e-12)


def test_op3_joint_names_and_axes_are_the_mjcf_ones():
    if not OP3_XML.is_file():
        pytest.skip(f"OP3 model not found at {OP3_XML}")
    joints = {
        j.get("name"): tuple(float(v) for v in j.get("axis").split())
        for j in ET.parse(OP3_XML).getroot().iter("joint")
        if j.get("axis")
    }
    robot = get_robot("op3")
    for name, axis in zip(robot.joint_names, robot.joint_axes):
        assert joints[name] == axis


def test_op3_fk_matches_mujoco():
    mujoco = pytest.importorskip("mujoco")
    if not OP3_XML.is_file():
        pytest.skip(f"OP3 model not found at {OP3_XML}")
    model = mujoco.MjModel.from_xml_path(str(OP3_XML))
    data = mujoco.MjData(model)
    robot = get_robot("op3")
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = rng.uniform(np.array(robot.joint_lower) * 0.5, np.array(robot.joint_upper) * 0.5)
        data.qpos[:] = 0
        data.qpos[3] = 1.0  # the free joint at the origin: body_link frame = world frame
        for name, angle in zip(robot.joint_names, q):
            data.qpos[model.joint(name).qposadr[0]] = angle
        mujoco.mj_kinematics(model, data)
        for side, body, cols in (
            (LEFT, "l_ank_roll_link", slice(0, 6)),
            (RIGHT, "r_ank_roll_link", slice(6, 12)),
        ):
            b = model.body(body).id
            rot = data.xmat[b].reshape(3, 3)
            ankle = data.xpos[b] + rot @ np.array([0.0241, 0.0, 0.0])  # ankle axes crossing
            pts = leg_points(robot, side, q[cols])
            _, r_foot = leg_fk(robot, side, q[cols])
            assert np.allclose(pts[0, 3], ankle, atol=1e-12)
            assert np.allclose(r_foot, rot, atol=1e-12)
