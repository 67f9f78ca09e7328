"""BalanceFeedback's foot placement and the support-phase clock, against hand-computed offsets."""

import math

import numpy as np
import pytest

from bipedlab.lipm.balance import FeedbackGains
from bipedlab.sim.feedback import BalanceFeedback, BodyState
from bipedlab.sim.playback import support_phase

ONLY_STEPPING = FeedbackGains(
    com_dcm=0.0,
    ankle_tilt=0.0,
    ankle_rate=0.0,
    ankle_dcm=0.0,
    hip_tilt=0.0,
    swing_tilt=0.0,
    step_dcm=1.0,
    max_step=0.05,
)
STILL = BodyState(0.0, 0.0, 0.0, 0.0, np.zeros(2), np.zeros(2), np.zeros(2))


def stabilizer(gains=ONLY_STEPPING):
    sens = np.random.default_rng(1).normal(size=(1, 12, 2))
    return BalanceFeedback(gains, np.ones(12), 0.5, sens), sens[0]


def test_support_phase_runs_from_0_to_1_within_each_phase():
    np.testing.assert_allclose(
        support_phase(np.array([1, 1, 0, 0, 0, -1])), [0.0, 0.5, 0.0, 1 / 3, 2 / 3, 0.0]
    )


def test_swing_foot_lands_displaced_by_the_sideways_dcm_error_then_the_feet_hand_over():
    fb, sens = stabilizer()
    error = np.array([0.02, 0.01])  # 2 cm ahead (ignored: forward gain 0), 1 cm to the left
    moved = np.array([0.0, 0.01])
    for phase in np.linspace(0.0, 0.79, 20):  # left stance, right swing
        fb.corrections(0, STILL, error, 0.0, 1, phase=phase)
    out = fb.corrections(0, STILL, error, 0.0, 1, phase=0.85)
    # The right foot 1 cm left relative to the pelvis = the pelvis 1 cm right over that foot.
    np.testing.assert_allclose(out[6:], sens[6:] @ -moved, atol=1e-15)
    np.testing.assert_allclose(out[:6], 0.0, atol=1e-15)
    # Double support: the landed (right) foot's offset returns to zero, the left one's follows.
    for phase in np.linspace(0.0, 0.9, 10):
        fb.corrections(0, STILL, np.zeros(2), 0.0, 0, phase=phase)
    out = fb.corrections(0, STILL, np.zeros(2), 0.0, 0, phase=1.0)
    np.testing.assert_allclose(out[6:], 0.0, atol=1e-15)
    np.testing.assert_allclose(out[:6], sens[:6] @ moved, atol=1e-15)
    # Next swing (left) starts from there: phase 0 changes nothing yet.
    out = fb.corrections(0, STILL, np.zeros(2), 0.0, -1, phase=0.0)
    np.testing.assert_allclose(out[:6], sens[:6] @ moved, atol=1e-15)


def test_sideways_is_across_the_heading_and_clipped():
    fb, sens = stabilizer()
    # Facing +y, the robot's left is -x: an error of 10 cm toward -x is 10 cm sideways, clipped
    # to 5 cm; one along +y is forward and ignored.
    out = fb.corrections(0, STILL, np.array([-0.10, 0.03]), math.pi / 2, -1, phase=0.9)
    np.testing.assert_allclose(out[:6], sens[:6] @ np.array([0.05, 0.0]), atol=1e-15)


def test_without_a_phase_there_is_no_foot_placement():
    fb, _ = stabilizer()
    out = fb.corrections(0, STILL, np.array([0.0, 0.05]), 0.0, 1)
    assert np.all(out == 0.0)


@pytest.mark.parametrize("forward", [0.0, 0.5])
def test_forward_placement_gain(forward):
    from dataclasses import replace

    fb, sens = stabilizer(replace(ONLY_STEPPING, step_dcm_forward=forward))
    out = fb.corrections(0, STILL, np.array([0.02, 0.0]), 0.0, 1, phase=0.9)
    np.testing.assert_allclose(out[6:], sens[6:] @ -np.array([forward * 0.02, 0.0]), atol=1e-15)
