"""Short walks of each robot (the CI form of the acceptance walks) and what the report measures."""

import math

import pytest
from sim_marks import profiled, requires_op3

from bipedlab.errors import ParameterError
from bipedlab.lipm.pattern import plan_walk
from bipedlab.lipm.preview import plan_with
from bipedlab.sim import TorsoPush, simulate_walk

SHORT = 0.5  # m: a few steps


@pytest.fixture(scope="module")
def af10_short(af10_sim):
    pattern = plan_walk("af10", distance=SHORT)
    return pattern, simulate_walk(pattern, model=af10_sim)


def test_af10_short_walk_stays_up_and_reports_everything(af10_short):
    pattern, report = af10_short
    assert not report.fell and report.fall_time is None and report.standing_at_end
    assert report.distance == pytest.approx(pattern.distance, abs=0.05)
    assert report.speed == pytest.approx(report.distance / report.duration)
    assert abs(report.lateral_drift) < 0.03 and abs(report.heading_error_deg) < 5
    assert report.max_tilt_deg < 10 and report.max_foot_slip < 0.01
    assert 0 < report.cop_tracking_rms < 0.05
    assert report.real_time_factor > 0 and report.sim_time > pattern.duration
    summary = report.summary()
    for key in (
        "fell",
        "fall_time",
        "distance",
        "duration",
        "lateral_drift",
        "heading_error_deg",
        "max_tilt_deg",
        "cop_tracking_rms",
        "robot",
        "real_time_factor",
    ):
        assert key in summary
    assert "trace" not in summary and report.trace.com.shape[1] == 3


@requires_op3
@pytest.mark.parametrize("generator", ["lipm", "preview"])
@pytest.mark.parametrize("feedback", [False, True])
def test_op3_short_walk(op3_sim, generator, feedback):
    robot = profiled("op3")
    pattern = plan_with(generator, robot, distance=SHORT)
    report = simulate_walk(pattern, robot, op3_sim, feedback=feedback)
    assert not report.fell, report.fall_reason
    assert report.standing_at_end
    assert report.distance > 0.8 * pattern.distance
    assert report.max_tilt_deg < 15


def test_feedforward_removes_the_servo_sag(af10_sim):
    pattern = plan_walk("af10", distance=SHORT)
    with_ff = simulate_walk(pattern, model=af10_sim, hold_time=0.2)
    without = simulate_walk(pattern, model=af10_sim, servo_feedforward=False, hold_time=0.2)
    drop = lambda r: pattern.com_height - r.trace.com[0, 2]  # noqa: E731  (CoM sag at the start)
    assert abs(drop(with_ff)) < 0.5 * abs(drop(without))


def test_a_hard_push_makes_a_fall_with_its_time(af10_sim):
    pattern = plan_walk("af10", distance=SHORT)
    report = simulate_walk(pattern, model=af10_sim, push=TorsoPush(6.0, 1.0))
    assert report.fell and report.fall_time > 1.0 and report.fall_reason
    assert report.push.startswith("+6 N s lateral")
    assert not report.standing_at_end


def test_push_syntax():
    p = TorsoPush.parse("0.3@4.5")
    assert (p.impulse, p.time, p.direction) == (0.3, 4.5, "lateral")
    assert p.force == pytest.approx(3.0) and p.active(4.55) and not p.active(4.61)
    assert TorsoPush.parse("-0.2@1:forward").direction == "forward"
    for bad in ("0.3", "x@1", "0.3@", "0.3@-1", "0.3@1:up", "nan@1"):
        with pytest.raises(ParameterError, match="push"):
            TorsoPush.parse(bad)


def test_pattern_of_another_robot_is_refused(af10_sim):
    pattern = plan_walk("op3", distance=SHORT)
    with pytest.raises(ParameterError, match="robot"):
        simulate_walk(pattern, "af10", af10_sim)


def test_turning_short_walk(af10_sim):
    pattern = plan_walk("af10", distance=SHORT, turn=math.radians(30))
    report = simulate_walk(pattern, model=af10_sim)
    assert not report.fell and abs(report.heading_error_deg) < 5
