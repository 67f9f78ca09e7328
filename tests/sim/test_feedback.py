"""A planned walk with feedback: the walking controller walks the pattern's footsteps in MuJoCo
(FootstepWalk); and the open-loop playback's support-phase clock."""

import math

import numpy as np
import pytest
from sim_marks import profiled

from bipedlab.lipm.pattern import plan_walk
from bipedlab.sim import simulate_walk
from bipedlab.sim.playback import support_phase


def test_support_phase_runs_from_0_to_1_within_each_phase():
    np.testing.assert_allclose(
        support_phase(np.array([1, 1, 0, 0, 0, -1])), [0.0, 0.5, 0.0, 1 / 3, 2 / 3, 0.0]
    )


def test_the_landings_are_the_patterns_swing_feet_at_touchdown():
    robot = profiled("af10")
    pattern = plan_walk(robot, distance=0.6, turn=math.radians(30))
    landings = pattern.landings()
    sides = [s for s, *_ in landings]
    assert sides == [(-1) ** k * sides[0] for k in range(len(sides))]  # alternating
    # the last landing brings the feet together where the pattern ends
    side, x, y, yaw = landings[-1]
    final = pattern.left_foot[-1] if side > 0 else pattern.right_foot[-1]
    assert (x, y, yaw) == pytest.approx((final[0], final[1], final[3]))
    # one landing per single-support phase
    sup = pattern.support
    assert len(landings) == int(np.sum((sup[1:] != sup[:-1]) & (sup[:-1] != 0)) + (sup[-1] != 0))


def test_op3_walks_the_plans_footsteps_with_feedback(op3_sim):
    robot = profiled("op3")
    pattern = plan_walk(robot, distance=0.6, turn=math.radians(30))
    report = simulate_walk(pattern, robot, op3_sim, feedback=True, settle_time=0.3, hold_time=0.5)
    assert report.feedback and not report.fell and report.standing_at_end
    # it ends where the plan does: the feet's midpoint and heading
    assert abs(report.forward_error) < 0.03 and abs(report.lateral_drift) < 0.03
    assert abs(report.heading_error_deg) < 5.0
    assert report.distance == pytest.approx(pattern.distance, rel=0.1)
    # the CoP tracks the controller's reference ZMP to within half a sole (the OP3's soft servos
    # lag it by ~50 ms: 5 cm rms on a 12 cm sole)
    assert report.cop_tracking_rms < 0.5 * robot.foot_length
