"""ROS 2 bags read back with rosbags itself: the plan's (or the measured) numbers and stamps."""

import math

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.export import measured_series, planned_series, read_bag, write_bag
from bipedlab.export.ros2_bag import (
    COM_TOPIC,
    FOOT_TOPICS,
    JOINT_STATES_TOPIC,
    zmp_topic,
)

rosbags = pytest.importorskip("rosbags", reason="the export extra (rosbags) is not installed")

OP3_LEG = (
    "l_hip_yaw",
    "l_hip_roll",
    "l_hip_pitch",
    "l_knee",
    "l_ank_pitch",
    "l_ank_roll",
    "r_hip_yaw",
    "r_hip_roll",
    "r_hip_pitch",
    "r_knee",
    "r_ank_pitch",
    "r_ank_roll",
)
START = 1_700_000_000_123_456_789  # ns: a stamp whose seconds and nanoseconds both matter


@pytest.fixture(scope="module")
def planned_bag(op3_pattern, tmp_path_factory):
    path = tmp_path_factory.mktemp("bag") / "walk"
    write_bag(planned_series(op3_pattern), path, start_ns=START)
    return path, read_bag(path)


def test_message_types_and_counts_as_rosbags_reads_them(planned_bag, op3_pattern):
    from rosbags.rosbag2 import Reader

    path, _ = planned_bag
    n = op3_pattern.n_samples
    with Reader(path) as reader:
        topics = {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
        # rosbags reports the end one past the last stamp (a half-open interval)
        assert reader.start_time == START and reader.end_time - 1 == START + round(4.25e9)
    assert topics == {
        "/joint_trajectory": ("trajectory_msgs/msg/JointTrajectory", 1),
        "/joint_states": ("sensor_msgs/msg/JointState", n),
        "/walk/com": ("geometry_msgs/msg/PointStamped", n),
        "/walk/zmp": ("geometry_msgs/msg/PointStamped", n),
        "/walk/left_foot": ("geometry_msgs/msg/PoseStamped", n),
        "/walk/right_foot": ("geometry_msgs/msg/PoseStamped", n),
    }


def test_planned_bag_holds_the_pattern_exactly(planned_bag, op3_pattern):
    _, bag = planned_bag
    p = op3_pattern
    ns = np.round(p.time * 1e9).astype(np.int64)
    assert tuple(bag["joint_names"]) == OP3_LEG == p.joint_names
    assert bag["trajectory_stamp"] == START
    np.testing.assert_array_equal(bag["time_from_start"], ns)
    np.testing.assert_array_equal(bag["positions"], p.joint_angles)  # float64 all the way
    assert bag["effort"] is None
    # Velocities: the spline's derivative, close to central differences of the angles.
    fd = np.gradient(p.joint_angles, p.time, axis=0)
    assert np.max(np.abs(bag["velocities"][1:-1] - fd[1:-1])) < 0.02 * np.max(np.abs(fd))
    for topic in (JOINT_STATES_TOPIC, COM_TOPIC, "/walk/zmp", *FOOT_TOPICS):
        np.testing.assert_array_equal(bag[topic]["stamp"], START + ns)
        np.testing.assert_array_equal(bag[topic]["log_time"], START + ns)
    np.testing.assert_array_equal(bag[JOINT_STATES_TOPIC]["position"], p.joint_angles)
    np.testing.assert_array_equal(bag[COM_TOPIC]["point"], p.com)
    np.testing.assert_array_equal(bag["/walk/zmp"]["point"][:, :2], p.zmp)
    assert not bag["/walk/zmp"]["point"][:, 2].any()
    for topic, foot in zip(FOOT_TOPICS, (p.left_foot, p.right_foot)):
        np.testing.assert_array_equal(bag[topic]["position"], foot[:, :3])
        # yaw -> quaternion about z -> yaw: exact to a few ulps
        dyaw = np.remainder(bag[topic]["yaw"] - foot[:, 3] + math.pi, 2 * math.pi) - math.pi
        assert np.max(np.abs(dyaw)) < 1e-14
    assert bag["custom"] == "robot=op3 source=planned"


def test_bag_replaces_its_own_export_and_refuses_anything_else(op3_pattern, tmp_path):
    series = planned_series(op3_pattern)
    path = tmp_path / "walk"
    write_bag(series, path)
    write_bag(series, path, start_ns=5)  # ours: replaced
    assert read_bag(path)["trajectory_stamp"] == 5
    foreign = tmp_path / "someone_elses"
    foreign.mkdir()
    (foreign / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    with pytest.raises(ParameterError, match="bipedlab did not write it"):
        write_bag(series, foreign)
    assert (foreign / "metadata.yaml").read_text() == "rosbag2_bagfile_information: {}\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["someone_elses", "walk"]  # no temp left


def test_measured_bag_holds_what_mujoco_measured(af10_walk, tmp_path):
    pattern, report = af10_walk
    tr = report.trace
    series = measured_series(report, pattern.joint_names)
    write_bag(series, tmp_path / "m")
    bag = read_bag(tmp_path / "m")
    np.testing.assert_array_equal(bag["positions"], tr.joint_angles)
    np.testing.assert_array_equal(bag["velocities"], tr.joint_velocities)
    np.testing.assert_array_equal(bag["effort"], tr.joint_torque)
    assert zmp_topic(series) == "/walk/cop" and "/walk/zmp" not in bag
    measured = np.all(np.isfinite(tr.cop), axis=1)
    assert 0 < measured.sum() == len(bag["/walk/cop"]["stamp"])
    np.testing.assert_array_equal(bag["/walk/cop"]["point"][:, :2], tr.cop[measured])
    np.testing.assert_array_equal(bag["/walk/left_foot"]["position"], tr.feet[:, 0])


def test_measured_joints_agree_with_the_other_measurements(af10_walk):
    """Independent checks of the recorded joints: speeds against differences of the angles, torque
    ratios against the trace's own saturation measure, angles near the plan."""
    _pattern, report = af10_walk
    tr = report.trace
    dt = tr.time[1] - tr.time[0]
    fd = np.diff(tr.joint_angles, axis=0) / dt
    mid = 0.5 * (tr.joint_velocities[1:] + tr.joint_velocities[:-1])
    assert np.sqrt(np.mean((fd - mid) ** 2)) < 0.05 * np.sqrt(np.mean(fd**2))
    ratio = np.max(np.abs(tr.joint_torque) / tr.torque_limit, axis=1)
    np.testing.assert_allclose(ratio, tr.torque_ratio, rtol=1e-12)
    assert np.max(np.abs(tr.joint_angles - tr.joint_reference)) < math.radians(15)
