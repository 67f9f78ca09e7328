"""Ankle, hip and swing-leg strategies (bipedlab.lipm.balance), by hand."""

import math

import numpy as np
import pytest

from bipedlab.lipm.balance import BalanceGains, pelvis_shift, strategy_angles
from bipedlab.lipm.robots import LEG_JOINTS

HIP_ROLL, HIP_PITCH, ANKLE_PITCH, ANKLE_ROLL = (
    LEG_JOINTS.index(n) for n in ("hip_roll", "hip_pitch", "ankle_pitch", "ankle_roll")
)


def test_left_stance_corrections_by_hand():
    g = BalanceGains()
    # torso pitched 0.02 rad forward at 0.1 rad/s; DCM 5 mm ahead and 2 mm left, heading 90 deg
    q = strategy_angles(g, 0.01, 0.02, -0.1, 0.1, (-0.002, 0.005), math.pi / 2, 0.25, +1)
    stance, swing = q[:6], q[6:]
    ex, ey = 0.005, 0.002  # the error in the heading frame
    assert stance[ANKLE_PITCH] == pytest.approx(0.5 * 0.02 + 0.05 * 0.1 + 0.5 * ex / 0.25)
    assert stance[ANKLE_ROLL] == pytest.approx(0.5 * 0.01 - 0.05 * 0.1 - 0.5 * ey / 0.25)
    assert stance[HIP_PITCH] == pytest.approx(0.3 * 0.02)
    assert stance[HIP_ROLL] == pytest.approx(0.3 * 0.01)
    assert swing[HIP_PITCH] == pytest.approx(-0.02) and swing[HIP_ROLL] == pytest.approx(-0.01)
    assert swing[ANKLE_PITCH] == 0.0


def test_double_support_makes_both_legs_stance_and_clips():
    g = BalanceGains(max_ankle=0.01)
    q = strategy_angles(g, 0.0, 1.0, 0.0, 0.0, (0.0, 0.0), 0.0, 0.25, 0)
    np.testing.assert_allclose(q[:6], q[6:])
    assert q[ANKLE_PITCH] == pytest.approx(0.01)  # clipped
    assert q[HIP_PITCH] == pytest.approx(0.2)  # max_hip
    np.testing.assert_allclose(pelvis_shift(g, (0.5, -0.1)), [-0.03, 0.01])


def test_robot_scale_by_hand_and_shared_with_the_feedback():
    """s = max(1, (m g z_c / k_p) / 0.345), length factor max(1, leg / 0.22); the simulator's
    stabilizer's gains follow the same rule plus its foot placement clip."""
    from dataclasses import fields

    from bipedlab.lipm.balance import DEFAULT_FEEDBACK, robot_scale, scale_to_robot

    size = dict(mass=31.6, com_height=0.548, servo_kp=75.0, leg_length=0.512)
    s, s_len = robot_scale(**size)
    assert s == pytest.approx(31.6 * 9.81 * 0.548 / 75.0 / 0.345)
    assert s_len == pytest.approx(0.512 / 0.22)
    assert robot_scale(mass=3.15, com_height=0.236, servo_kp=30.0, leg_length=0.2) == (1.0, 1.0)
    g = scale_to_robot(BalanceGains(), **size)
    assert g.ankle_dcm == pytest.approx(s * 0.5) and g.max_hip == pytest.approx(s * 0.2)
    assert g.max_shift == pytest.approx(s_len * 0.03)
    assert (g.com_dcm, g.swing_tilt) == (0.1, 1.0)
    fb = scale_to_robot(DEFAULT_FEEDBACK, **size)
    for f in fields(BalanceGains):
        assert getattr(fb, f.name) == pytest.approx(getattr(g, f.name))
    assert fb.max_step == pytest.approx(s_len * DEFAULT_FEEDBACK.max_step)
    assert fb.step_dcm == DEFAULT_FEEDBACK.step_dcm
