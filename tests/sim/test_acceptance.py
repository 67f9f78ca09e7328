"""The issue's acceptance walks at full distance (``slow``: run with BIPEDLAB_FULL=1).

The short forms of these walks run in the normal suite (test_playback.py).
"""

import math

import pytest
from sim_marks import profiled, requires_op3

from bipedlab.lipm.preview import plan_with
from bipedlab.sim import TorsoPush, simulate_walk

pytestmark = pytest.mark.slow

GENERATORS = ["lipm", "preview"]


def walk(sim, generator, feedback=False, turn_deg=0.0, push=None, robot="op3"):
    bot = profiled(robot)
    pattern = plan_with(generator, bot, distance=2.8, turn=math.radians(turn_deg))
    return simulate_walk(pattern, bot, sim, feedback=feedback, push=push)


def assert_walked(report, speed):
    assert not report.fell, f"fell at {report.fall_time} s: {report.fall_reason}"
    assert report.standing_at_end
    assert report.distance > 0.9 * 2.8
    assert report.speed >= speed


@requires_op3
@pytest.mark.parametrize("generator", GENERATORS)
def test_op3_walks_2_8_m_straight_at_0_2_m_per_s(op3_sim, generator):
    report = walk(op3_sim, generator)
    assert_walked(report, 0.2)
    assert abs(report.lateral_drift) < 0.1 and abs(report.heading_error_deg) < 5


@requires_op3
@pytest.mark.parametrize("generator", GENERATORS)
def test_op3_walks_while_turning_90_degrees(op3_sim, generator):
    report = walk(op3_sim, generator, turn_deg=90.0)
    assert_walked(report, 0.2)
    assert abs(report.heading_error_deg) < 15


@requires_op3
@pytest.mark.parametrize("generator", GENERATORS)
def test_op3_with_feedback_walks_at_0_25_m_per_s(op3_sim, generator):
    assert_walked(walk(op3_sim, generator, feedback=True), 0.25)


@requires_op3
@pytest.mark.parametrize("generator", GENERATORS)
@pytest.mark.parametrize("impulse", [0.3, -0.3])
def test_op3_with_feedback_survives_a_lateral_push_mid_walk(op3_sim, generator, impulse):
    report = walk(op3_sim, generator, feedback=True, push=TorsoPush(impulse, 5.0))
    assert not report.fell, f"fell at {report.fall_time} s: {report.fall_reason}"
    assert report.standing_at_end


@pytest.mark.parametrize("generator", GENERATORS)
def test_af10_walks_the_papers_demo_and_stops(af10_sim, generator):
    report = walk(af10_sim, generator, robot="af10")
    assert_walked(report, 0.3)
    assert abs(report.lateral_drift) < 0.05 and abs(report.heading_error_deg) < 5
