"""The walking controller's balance strategies (bipedlab.lipm.balance) as the pelvis and sole tilts
it commands, against the formulas by hand."""

import math

import numpy as np
import pytest

from bipedlab.lipm.balance import BalanceGains, clamp
from bipedlab.lipm.robots import get_robot
from bipedlab.lipm.walking_controller import MeasuredState, WalkingController, WalkingParams


def _standing(**gains):
    ctrl = WalkingController(
        get_robot("op3"), 0.004, WalkingParams(step_width=0.08, balance=BalanceGains(**gains))
    )
    ctrl.step(
        MeasuredState(
            np.zeros(2), np.zeros(2), np.array([[0, 0.04, 0], [0, -0.04, 0]]), np.zeros(2)
        )
    )
    return ctrl


def test_the_tilts_by_hand():
    g = BalanceGains()
    ctrl = _standing()
    state = ctrl.reference_state()
    state.roll, state.pitch, state.roll_rate, state.pitch_rate = 0.01, 0.02, -0.1, 0.1
    heading = math.pi / 2
    error = (-0.002, 0.005)  # the DCM 5 mm ahead of a robot heading +y, 2 mm to its left
    tilt, soles = ctrl._balance(state, error, heading)
    ex, ey = 0.005, 0.002
    z = ctrl.com_height
    assert tilt == pytest.approx((-g.hip_tilt * 0.02, -g.hip_tilt * 0.01))
    pitch = g.ankle_tilt * 0.02 + g.ankle_rate * 0.1 + g.ankle_dcm * ex / z
    roll = g.ankle_tilt * 0.01 - g.ankle_rate * 0.1 - g.ankle_dcm * ey / z
    # standing: both soles are stance soles
    assert soles == [pytest.approx((pitch, roll))] * 2


def test_the_tilts_are_clipped():
    ctrl = _standing(max_ankle=0.01, max_hip=0.05)
    state = ctrl.reference_state()
    state.pitch = 1.0
    tilt, soles = ctrl._balance(state, (0.0, 0.0), 0.0)
    assert tilt[0] == pytest.approx(-0.05)
    assert soles[0][0] == pytest.approx(0.01)
    assert clamp(3.0, 2.0) == 2.0 and clamp(-3.0, 2.0) == -2.0
