"""The metrics of a trace (bipedlab.sim.metrics), each against a closed form or a count by hand."""

import numpy as np
import pytest

from bipedlab.lipm.robots import get_robot
from bipedlab.sim.metrics import (
    WalkTrace,
    cop_margin,
    foot_slip,
    heading_velocity,
    mean_velocity,
    midpoint_path_length,
)


def test_heading_velocity_of_a_circle_is_its_speed_along_the_heading():
    """A CoM on a circle of radius R at rate w, heading along the tangent: forward speed R w (the
    chord over a window of length s shortens it by sin(w s / 2) / (w s / 2)), no sideways speed,
    turn rate w."""
    R, w, window = 0.5, 0.3, 0.64
    t = np.arange(0, 10, 0.004)
    com = np.column_stack([R * np.sin(w * t), R * (1 - np.cos(w * t))])
    tc, v = heading_velocity(t, com, w * t, window)
    assert tc[0] >= window / 2 - 1e-9 and tc[-1] <= t[-1] - window / 2 + 1e-9
    x = w * window / 2
    np.testing.assert_allclose(v[:, 0], R * w * np.sin(x) / x, rtol=2e-3)
    np.testing.assert_allclose(v[:, 1], 0.0, atol=2e-4)
    np.testing.assert_allclose(v[:, 2], w, rtol=1e-9)


def _trace(n, **columns):
    base = dict(
        time=np.arange(n) * 0.01,
        com=np.zeros((n, 3)),
        com_velocity=np.zeros((n, 3)),
        torso_rpy=np.zeros((n, 3)),
        feet=np.zeros((n, 2, 3)),
        feet_yaw=np.zeros((n, 2)),
        foot_force=np.zeros((n, 2)),
        cop=np.full((n, 2), np.nan),
        foot_cop=np.full((n, 2, 2), np.nan),
        support_measured=np.zeros(n, int),
        zmp_reference=np.zeros((n, 2)),
        com_reference=np.zeros((n, 3)),
        support=np.zeros(n, int),
        command=np.zeros((n, 3)),
        torque_ratio=np.zeros(n),
        saturated=np.zeros(n, bool),
        clipped=np.zeros(n, bool),
        rate_limited=np.zeros(n, bool),
        joint_angles=np.zeros((n, 12)),
        joint_velocities=np.zeros((n, 12)),
        joint_reference=np.zeros((n, 12)),
        joint_torque=np.zeros((n, 12)),
        torque_limit=np.ones(12),
    )
    base.update(columns)
    return WalkTrace(**base)


def test_mean_velocity_of_a_straight_walk_with_sway_is_its_speed():
    """A CoM at 0.2 m/s forward swaying +-2 cm at the step frequency: the two-step windows cancel
    the sway, the mean is the forward speed."""
    T = 0.3
    t = np.arange(0, 6, 0.004)
    com = np.column_stack([0.2 * t, 0.02 * np.sin(np.pi * t / T), np.zeros_like(t)])
    tr = _trace(len(t), time=t, com=com)
    (vx, vy, wz), speeds = mean_velocity(tr, 1.0, 5.0, 2 * T)
    assert vx == pytest.approx(0.2, rel=1e-3) and abs(vy) < 2e-3 and wz == 0.0
    assert np.all(speeds < 0.21)


def test_a_span_shorter_than_the_window_is_one_window():
    """A row shorter than its window (a large robot's slow steps in a 3 s command): the whole span
    is measured as one window, also when no sample lies exactly in its middle (it read NaN)."""
    t = np.arange(0, 3.0001, 0.004)
    com = np.column_stack([0.2 * t, 0.05 * t, np.zeros_like(t)])
    tr = _trace(len(t), time=t, com=com)
    (vx, vy, wz), speeds = mean_velocity(tr, 1.5, 3.0, 1.56)
    assert (vx, vy, wz) == pytest.approx((0.2, 0.05, 0.0), abs=1e-12) and len(speeds) == 1
    tc, v = heading_velocity(t[375:], com[375:], np.zeros(len(t) - 375), 10.0)
    assert len(tc) == 1 and tc[0] == pytest.approx(2.25) and v[0, 0] == pytest.approx(0.2)


def test_cop_margin_is_inside_the_loaded_sole_in_single_support_only():
    robot = get_robot("af10")
    feet = np.array([[[0, 0.025, 0.035], [0, -0.025, 0.035]]] * 3)
    foot_cop = np.full((3, 2, 2), np.nan)
    foot_cop[0, 0] = [0.0, 0.025 + 0.01]  # 1 cm outboard of the left ankle
    foot_cop[1, 0] = [0.07 + 0.02, 0.025]  # 3 cm beyond the toe: negative
    foot_cop[2] = [[0.0, 0.025], [0.0, -0.025]]
    tr = _trace(3, feet=feet, foot_cop=foot_cop, support_measured=np.array([1, 1, 0]))
    m = cop_margin(tr, robot.foot_length, robot.foot_width, robot.sole_center)
    assert m[0] == pytest.approx(
        min(robot.foot_length / 2, robot.foot_width / 2 - abs(0.01 - robot.sole_center[1]))
    )
    assert m[1] == pytest.approx(robot.foot_length / 2 - 0.09)
    assert np.isnan(m[2])  # double support


def test_foot_slip_is_the_largest_slide_while_on_the_ground():
    n = 6
    feet = np.zeros((n, 2, 3))
    feet[:, 0, 0] = [0.0, 0.001, 0.003, 0.5, 0.5, 0.502]  # lifted at tick 3 (swing: not slip)
    support = np.array([1, 1, 1, -1, 0, 0])
    assert foot_slip(_trace(n, feet=feet, support_measured=support)) == pytest.approx(0.003)


def test_midpoint_path_counts_double_supports_and_exchanges_only():
    feet = np.zeros((5, 2, 3))
    feet[:, 0, 0] = [0, 0.1, 0.2, 0.2, 0.2]  # the left foot swings 0.2 m (ticks 1-2)
    support = np.array([0, -1, -1, 0, 0])
    assert midpoint_path_length(feet, support) == pytest.approx(0.1)
