"""The sampled walking pattern: the paper's demo, eq. 13, eq. 10, continuity, feet, IK, files, errors."""

import math

import numpy as np
import pytest

import bipedlab.lipm.pattern as pattern_module
from bipedlab.errors import ParameterError, PlanError
from bipedlab.lipm.kinematics import LEFT, RIGHT, leg_fk
from bipedlab.lipm.pattern import WalkPattern, plan_walk
from bipedlab.lipm.pendulum import GRAVITY, time_constant
from bipedlab.lipm.robots import get_robot

DEMO = dict(step_length=0.2, step_width=0.05, single_support=0.34, com_height=0.3, distance=2.8)


@pytest.fixture(scope="module")
def demo():
    return plan_walk("af10", **DEMO)


@pytest.fixture(scope="module")
def op3_walk():
    return plan_walk("op3", distance=2.8)


def test_the_paper_demo_walks_2_8_m_and_stops(demo):
    plan = demo.footprints()
    assert plan.path_length == pytest.approx(2.8, abs=1e-9)
    assert np.allclose(plan.final_pose, [2.8, 0.0, 0.0], atol=1e-12)
    assert np.linalg.norm(demo.final_com_velocity) < 0.01
    assert np.allclose(demo.com[-1, :2], [2.8, 0.0], atol=1e-3)
    assert demo.n_steps == 15
    assert np.all(demo.com[:, 2] == 0.3)  # constant CoM height (z'' = 0, eq. 10)


def test_steady_steps_end_with_the_velocity_of_eq_13(demo):
    tc = time_constant(0.3)
    c, s = math.cosh(0.34 / tc), math.sinh(0.34 / tc)
    plan = demo.footprints()
    checked = 0
    for k in range(3, demo.n_steps - 1):  # the single supports between start and stop
        j = int(np.argmin(np.abs(demo.time - (0.5 + 0.34 * k))))  # end of single support k
        n = 1 if plan.side[k] == LEFT else 2  # the paper's step parity
        vx = (-1) ** (n + 1) * 0.025 * (c - 1) / (tc * s)  # paper lateral (its +x: our -y)
        vy = 0.1 * (c + 1) / (tc * s)
        assert np.max(np.abs(demo.com_velocity[j, :2] - [vy, -vx])) < 1e-9
        checked += 1
    assert checked == 11


def test_single_support_obeys_the_lipm_by_finite_differences():
    walk = plan_walk("af10", distance=0.8, rate=5000.0)
    x = walk.com[:, :2]
    h = 1.0 / 5000.0
    acc = (x[2:] - 2 * x[1:-1] + x[:-2]) / h**2
    same = (
        (walk.support[1:-1] != 0)
        & (walk.support[2:] == walk.support[1:-1])
        & (walk.support[:-2] == walk.support[1:-1])
        & (walk.step[2:] == walk.step[:-2])
    )
    assert same.sum() > 5000
    # x'' = (g / z_c) x with x measured from the support ankle (the ZMP)
    want = GRAVITY / 0.3 * (x[1:-1] - walk.zmp[1:-1])
    assert np.max(np.abs(acc - want)[same]) < 1e-6
    stance = np.where(
        (walk.support == LEFT)[:, None], walk.left_foot[:, :2], walk.right_foot[:, :2]
    )
    single = walk.support != 0
    assert np.allclose(walk.zmp[single], stance[single], atol=1e-15)


def test_com_position_and_velocity_are_continuous_across_steps():
    walk = plan_walk("op3", distance=1.0, rate=2000.0)  # with double support
    dt = 1.0 / 2000.0
    acc = walk.com_acceleration[:, :2]
    a_max = np.max(np.abs(acc))
    jerk_room = 1.05  # the acceleration changes within a sample at support exchanges
    assert np.max(np.abs(np.diff(walk.com_velocity[:, :2], axis=0))) <= jerk_room * a_max * dt
    v_max = np.max(np.abs(walk.com_velocity[:, :2]))
    assert np.max(np.abs(np.diff(walk.com[:, :2], axis=0))) <= 1.0001 * v_max * dt
    # and the velocity integrates to the position (no hidden jump between samples)
    integrated = (
        walk.com[0, :2]
        + np.cumsum(0.5 * (walk.com_velocity[1:, :2] + walk.com_velocity[:-1, :2]), axis=0) * dt
    )
    assert np.max(np.abs(integrated - walk.com[1:, :2])) < 1e-5


def test_swing_foot_lifts_and_lands_softly(demo):
    lift = np.maximum(demo.left_foot[:, 2], demo.right_foot[:, 2])
    assert lift.max() == pytest.approx(0.04, abs=1e-3)  # af10's step height at mid-swing
    dt = demo.time[1] - demo.time[0]
    for foot in (demo.left_foot, demo.right_foot):
        vel = np.diff(foot[:, :3], axis=0) / dt
        grounded = (foot[:-1, 2] == 0) & (foot[1:, 2] == 0)
        assert np.max(np.abs(vel[grounded])) < 1e-12  # a foot on the ground does not slide
        # at lift-off and touch-down (first and last swing samples) the speed is small
        moving = np.flatnonzero(~grounded)
        edges = np.concatenate(
            [moving[np.diff(moving, prepend=-10) > 1], moving[np.diff(moving, append=10**9) > 1]]
        )
        assert np.max(np.linalg.norm(vel[edges], axis=1)) < 0.05


def test_joint_angles_put_the_feet_where_the_pattern_says(op3_walk):
    robot = get_robot("op3")
    pelvis = op3_walk.pelvis_position(robot)
    c, s = np.cos(op3_walk.pelvis_yaw), np.sin(op3_walk.pelvis_yaw)
    for side, foot, cols in (
        (LEFT, op3_walk.left_foot, slice(0, 6)),
        (RIGHT, op3_walk.right_foot, slice(6, 12)),
    ):
        p, _ = leg_fk(robot, side, op3_walk.joint_angles[:, cols])
        world = pelvis + np.column_stack(
            [c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1], p[:, 2]]
        )
        assert np.max(np.abs(world - foot[:, :3])) < 1e-9
    assert np.all(op3_walk.joint_angles >= np.array(robot.joint_lower) - 1e-9)
    assert np.all(op3_walk.joint_angles <= np.array(robot.joint_upper) + 1e-9)


def test_op3_defaults_walk_2_8_m_faster_than_0_2_m_per_s(op3_walk):
    plan = op3_walk.footprints()
    assert plan.path_length == pytest.approx(2.8, abs=1e-6)
    assert plan.path_length / op3_walk.walk_duration >= 0.2  # walking time: standing still excluded
    assert np.linalg.norm(op3_walk.final_com_velocity) < 0.01
    assert op3_walk.joint_names[0] == "l_hip_yaw" and op3_walk.joint_names[11] == "r_ank_roll"


def test_csv_round_trip_gives_the_same_values(demo, tmp_path):
    path = demo.to_csv(tmp_path / "walk.csv")
    back = WalkPattern.from_csv(path)
    for name in (
        "time",
        "com",
        "com_velocity",
        "zmp",
        "left_foot",
        "right_foot",
        "support",
        "step",
        "pelvis_yaw",
        "joint_angles",
    ):
        assert np.array_equal(getattr(back, name), getattr(demo, name)), name
    assert back.joint_names == demo.joint_names and back.robot == "af10"
    assert back.com_height == 0.3


def test_missing_or_foreign_csv_is_a_parameter_error(tmp_path):
    with pytest.raises(ParameterError, match="existing walk CSV"):
        WalkPattern.from_csv(tmp_path / "missing.csv")
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ParameterError, match="WalkPattern.to_csv"):
        WalkPattern.from_csv(tmp_path / "other.csv")


def test_a_quarter_turn_ends_at_the_arc_end_within_1_cm_and_1_degree():
    walk = plan_walk("af10", distance=1.5, turn=math.pi / 2)
    radius = 1.5 / (math.pi / 2)
    mid = 0.5 * (walk.left_foot[-1, :2] + walk.right_foot[-1, :2])
    assert np.linalg.norm(mid - [radius, radius]) < 0.01
    assert abs(math.degrees(walk.pelvis_yaw[-1]) - 90.0) < 1.0
    assert np.linalg.norm(walk.final_com_velocity) < 0.01


@pytest.mark.parametrize("robot", ["af10", "op3"])
def test_walk_to_a_goal_pose_ends_there_within_1_cm_and_1_degree(robot):
    goal = (1.2, -0.6, math.radians(-60))
    walk = plan_walk(robot, goal=goal)
    mid = 0.5 * (walk.left_foot[-1, :2] + walk.right_foot[-1, :2])
    assert np.linalg.norm(mid - goal[:2]) < 0.01
    assert abs(math.degrees(math.remainder(walk.pelvis_yaw[-1] - goal[2], 2 * math.pi))) < 1.0
    assert np.linalg.norm(walk.com[-1, :2] - goal[:2]) < 0.01


@pytest.fixture
def no_sampling(monkeypatch):
    """Fail the test if the pattern is ever sampled."""

    def boom(*args, **kwargs):
        raise AssertionError("sampled before validating")

    monkeypatch.setattr(pattern_module, "sample_phases", boom)


@pytest.mark.parametrize(
    "kwargs, name, valid",
    [
        (dict(single_support=-0.3), "single_support", r"0\.05 <= value <= 5\.0 s"),
        (dict(step_length=0.5), "step_length", r"<= 0\.26 m"),
        (dict(com_height=0.4), "com_height", r"< 0\.365 m"),
        (dict(step_width=0.02), "step_width", r"0\.045 <= value <= 0\.14 m"),
        (dict(rate=-100.0), "rate", r"10\.0 <= value <= 5000\.0 Hz"),
        (dict(distance=-1.0), "distance", r"0\.0 <= value <= 1000\.0 m"),
        (dict(turn=100.0), "turn", r"rad"),
        (dict(goal=(1.0, float("nan"), 0.0)), "goal", "3 finite numbers"),
    ],
)
def test_bad_input_fails_before_sampling_with_name_and_range(no_sampling, kwargs, name, valid):
    with pytest.raises(ParameterError, match=f"invalid {name} = .*expected .*{valid}") as info:
        plan_walk("af10", **kwargs)
    assert info.value.name == name


def test_unknown_robot(no_sampling):
    with pytest.raises(ParameterError, match="invalid robot = 'nao': expected af10 or op3"):
        plan_walk("nao")


def test_a_step_the_leg_cannot_reach_names_the_longest_one_that_it_can():
    # z_c just under the straight-leg height: 0.2 m steps are out of reach
    with pytest.raises(
        ParameterError,
        match=r"invalid step_length = 0\.2: expected <= 0\.\d+ m, "
        r"the longest step af10's legs reach",
    ) as info:
        plan_walk("af10", com_height=0.355, distance=1.0)
    best = float(str(info.value).split("<= ")[1].split(" m")[0])
    plan_walk("af10", com_height=0.355, distance=1.0, step_length=best * 0.98)  # and it does


def test_a_too_short_start_shift_is_a_plan_error():
    robot = get_robot("af10")
    from bipedlab.lipm.footsteps import straight_plan
    from bipedlab.lipm.pattern import generate_pattern

    gait = robot.gait.with_(start_shift=0.05)
    with pytest.raises(PlanError, match="start_shift"):
        generate_pattern(robot, gait, straight_plan(robot, gait, 1.0))
