"""Footstep plans: files, start and stop sizing, turning (eq. 14), goals, per-robot limits."""

import math

import numpy as np
import pytest

from bipedlab.errors import ModelNotFoundError, OptionalDependencyError, ParameterError, PlanError
from bipedlab.lipm.footsteps import (
    FootstepPlan,
    arc_plan,
    free_turn,
    goal_plan,
    place_footprints,
    soles_overlap,
    straight_plan,
    transition_sizing,
    waypoint_plan,
)
from bipedlab.lipm.pendulum import time_constant
from bipedlab.lipm.robots import get_robot

AF10 = get_robot("af10")


def _robot(name: str):
    """A built-in robot; the OP3 is read from its model file, and the test skips without it."""
    try:
        return get_robot(name)
    except (ModelNotFoundError, OptionalDependencyError) as exc:
        pytest.skip(f"{name} is not available here: {exc}")


@pytest.fixture(scope="module")
def demo_plan():
    return straight_plan(AF10, AF10.gait, 2.8)


def test_plan_arrays_are_immutable(demo_plan):
    with pytest.raises(ValueError):
        demo_plan.position[0, 0] = 1.0
    with pytest.raises(AttributeError):
        demo_plan.yaw = np.zeros(3)


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_files_round_trip_to_the_same_values(demo_plan, tmp_path, suffix):
    path = demo_plan.save(tmp_path / f"plan{suffix}")
    back = FootstepPlan.load(path)
    for name in ("position", "yaw", "side"):
        assert np.array_equal(getattr(back, name), getattr(demo_plan, name))


def test_missing_or_bad_plan_file(tmp_path):
    with pytest.raises(ParameterError, match="existing footstep CSV"):
        FootstepPlan.from_csv(tmp_path / "nope.csv")
    (tmp_path / "bad.csv").write_text("index,side,x\n1,2\n")
    with pytest.raises(ParameterError, match="FootstepPlan.to_csv"):
        FootstepPlan.from_csv(tmp_path / "bad.csv")


def test_demo_walks_2_8_m_small_first_step_steady_steps_one_larger_last(demo_plan):
    geom = demo_plan.step_geometry()
    lengths, widths = geom[:, 0], geom[:, 1]
    assert demo_plan.path_length == pytest.approx(2.8, abs=1e-9)
    assert np.allclose(demo_plan.final_pose, [2.8, 0.0, 0.0], atol=1e-12)
    assert np.allclose(lengths[2:-2], 0.2, atol=1e-12)  # the paper's 2y
    assert np.allclose(widths[2:-3], 0.05, atol=1e-12)  # the paper's 2x
    assert 0.25 * 0.2 <= lengths[0] < 0.2  # start with a small step
    assert lengths[-1] == 0.0  # the trailing foot closes beside the last one
    # stop with one larger step: the capture point of the steady primitive, y (1 + coth(T_s/2T_c))
    tc = time_constant(0.3)
    assert lengths[-2] == pytest.approx(0.1 * (1 + 1 / math.tanh(0.34 / (2 * tc))), abs=1e-9)
    assert lengths[-2] > 0.2


def test_transition_sizing_matches_the_capture_point_in_closed_form():
    sizing = transition_sizing(AF10.gait)
    tc = time_constant(0.3)
    assert sizing.last_step == pytest.approx(0.5 * (1 + 1 / math.tanh(0.34 / (2 * tc))), abs=1e-9)
    # a shorter first step needs a longer second one (about exp(-T_s / T_c) per metre)
    assert sizing.second_step_per_first == pytest.approx(-math.exp(-0.34 / tc), rel=0.01)
    assert sizing.second_step_per_length > 1.0


def test_a_quarter_turn_arc_ends_at_the_arc_end_within_1_cm_and_1_degree():
    plan = arc_plan(AF10, AF10.gait, 1.5, math.pi / 2)
    radius = 1.5 / (math.pi / 2)
    x, y, yaw = plan.final_pose
    assert math.hypot(x - radius, y - radius) < 0.01
    assert abs(math.degrees(yaw) - 90.0) < 1.0
    turns = plan.step_geometry()[:, 2]
    assert np.all(np.abs(turns) <= AF10.limits.max_turn + 1e-12)
    assert np.sum(turns) == pytest.approx(math.pi / 2, abs=1e-12)


def test_eq_14_placement_of_a_turning_step():
    # one step of length l turning by d: each half-primitive rotated by its own heading
    plan = place_footprints([0.2, 0.0], [0.0, 0.0, 0.3, 0.3], 0.05, +1)
    half = np.array([0.1, 0.025])  # stance right: the CoM ends on its left
    rot = np.array([[math.cos(0.3), -math.sin(0.3)], [math.sin(0.3), math.cos(0.3)]])
    assert np.allclose(plan.position[2], plan.position[1] + half + rot @ half, atol=1e-15)


@pytest.mark.parametrize("name", ["af10", "op3"])
def test_turning_in_place_keeps_the_soles_apart(name):
    robot = _robot(name)
    plan = arc_plan(robot, robot.gait, 0.0, math.pi)
    assert np.allclose(plan.final_pose[:2], 0.0, atol=1e-12)
    assert abs(plan.final_pose[2]) == pytest.approx(math.pi, abs=1e-9)
    turns = np.abs(plan.step_geometry()[:, 2])
    assert turns.max() <= free_turn(robot, robot.gait.step_width) + 1e-12
    plan.check(robot)  # no overlap, within limits


@pytest.mark.parametrize("goal", [(1.0, 0.5, math.pi / 2), (-0.4, 0.3, -1.0), (0.5, -0.2, 0.0)])
def test_goal_plans_end_exactly_at_the_goal(goal):
    op3 = _robot("op3")
    plan = goal_plan(op3, op3.gait, goal)
    assert np.allclose(plan.final_pose[:2], goal[:2], atol=1e-9)
    assert math.remainder(plan.final_pose[2] - goal[2], 2 * math.pi) == pytest.approx(0, abs=1e-9)


def test_waypoints_are_visited_in_order():
    pts = [(0.5, 0.0), (0.5, 0.5)]
    op3 = _robot("op3")
    plan = waypoint_plan(op3, op3.gait, pts, final_yaw=math.pi)
    mids = 0.5 * (plan.position[1:] + plan.position[:-1])
    for p in pts:
        assert np.min(np.linalg.norm(mids - p, axis=1)) < 0.06
    assert np.allclose(plan.final_pose, [0.5, 0.5, math.pi], atol=1e-9)


def test_steps_beyond_the_robot_limits_are_refused_with_the_range():
    too_long = place_footprints([0.4, 0.0], [0.0] * 4, 0.05, +1)
    with pytest.raises(PlanError, match=r"step 1: length 0\.4000 m .*<= 0\.26 m"):
        too_long.check(AF10)
    too_narrow = place_footprints([0.1, 0.0], [0.0] * 4, 0.03, +1)
    with pytest.raises(PlanError, match=r"step 1: width 0\.0300 m .*0\.045 <= width"):
        too_narrow.check(AF10)
    sharp = place_footprints([0.1, 0.0], [0.0, 0.0, 0.6, 0.6], 0.05, +1)
    with pytest.raises(PlanError, match=r"turn 34\.38 deg"):
        sharp.check(AF10)


def test_sole_overlap_test():
    # soles 0.06 m wide, centred 0.01 m outboard: ankles 0.05 m apart leave a 0.01 m gap
    apart = soles_overlap(AF10, [0, 0.025], 0.0, +1, [0, -0.025], 0.0, -1)
    crossed = soles_overlap(AF10, [0, 0.0], 0.0, +1, [0.05, -0.005], 0.3, -1)
    assert not apart[0] and crossed[0]


def test_plans_reject_nonalternating_sides():
    with pytest.raises(PlanError, match="alternate"):
        FootstepPlan(np.zeros((3, 2)), np.zeros(3), [1, 1, -1])
