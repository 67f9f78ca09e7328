"""The Booster T1 in MuJoCo: read from its MJCF, it needs the walking controller's feedback to
stand and walk."""

import math

import mujoco
import numpy as np
import pytest
from sim_marks import requires_t1

from bipedlab.lipm.pattern import plan_walk
from bipedlab.lipm.robot_model import load_builtin
from bipedlab.lipm.robots import get_robot
from bipedlab.sim import simulate_walk

pytestmark = requires_t1


def test_t1_home_pose_on_its_servos_alone_tips_forward_within_2_s():
    """The model's claim (PROVENANCE): its servos are softer than gravity's toppling stiffness."""
    model, _ = load_builtin("t1")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    trunk = model.body("Trunk").id
    pitch = []
    for _ in range(int(round(2.0 / model.opt.timestep))):
        mujoco.mj_step(model, data)
        pitch.append(math.degrees(math.asin(-data.xmat[trunk][6])))
    assert max(pitch) > 30.0  # forward (nose down) by more than 30 deg after 2 s
    assert pitch[int(0.5 / model.opt.timestep)] < 5.0  # and not at once: a slow topple


def test_t1_sim_model_resolves_every_leg_joint(t1_sim):
    robot = get_robot("t1")
    assert [j.name for j in t1_sim.legs] == list(robot.joint_names)
    assert np.all(t1_sim.leg_signs == 1.0)
    assert len(t1_sim.held_actuators) == 11  # head, arms, waist
    np.testing.assert_allclose(t1_sim.held_targets[3], -1.4)  # arms down, as keyframe "home"
    assert t1_sim.torque_limits()[3, 1] == 60.0  # knee: the joint's actuatorfrcrange


@pytest.mark.parametrize("hold", [3.0, pytest.param(10.0, marks=pytest.mark.slow)])
def test_t1_stands_with_balance_feedback_and_falls_without(t1_sim, hold):
    robot = get_robot("t1")
    pattern = plan_walk(robot, distance=0.2)
    with_fb = simulate_walk(pattern, robot, t1_sim, feedback=True, settle_time=0.3, hold_time=hold)
    assert not with_fb.fell and with_fb.standing_at_end
    assert with_fb.max_tilt_deg < 10.0
    without = simulate_walk(pattern, robot, t1_sim, feedback=False, settle_time=0.3, hold_time=hold)
    assert without.fell


# ---------------------------------------------------------------------------------------------
# Walking the derived gait's footsteps with the walking controller (no tuning).


def t1_walk(t1_sim, distance, turn_deg=0.0, push=None, **kwargs):
    robot = get_robot("t1")
    pattern = plan_walk(robot, distance=distance, turn=math.radians(turn_deg))
    return simulate_walk(pattern, robot, t1_sim, feedback=True, push=push, **kwargs)


@pytest.mark.parametrize("distance", [1.0, pytest.param(2.8, marks=pytest.mark.slow)])
def test_t1_walks_its_derived_gait_and_stops_standing(t1_sim, distance):
    report = t1_walk(t1_sim, distance)
    assert not report.fell and report.standing_at_end
    # the feet's path: the plan's, plus what the DCM feedback moved the landings by sideways
    assert report.distance == pytest.approx(distance, rel=0.08)
    assert abs(report.forward_error) < 0.05 * distance
    # its torso on 75 N m/rad hips sways (the walking controller lets the DCM, not stiff joint
    # corrections, carry it): under 10 degrees
    assert report.max_tilt_deg < 10.0
    assert report.saturated_fraction < 0.2


@pytest.mark.parametrize(
    ("distance", "turn"), [(0.8, 45.0), pytest.param(1.5, 90.0, marks=pytest.mark.slow)]
)
def test_t1_turns_while_walking(t1_sim, distance, turn):
    report = t1_walk(t1_sim, distance, turn)
    assert not report.fell and report.standing_at_end
    assert abs(report.heading_error_deg) < 5.0
    assert report.distance == pytest.approx(distance, rel=0.05)
    final_yaw = math.degrees(report.trace.torso_rpy[-1, 2])
    assert final_yaw == pytest.approx(turn, abs=5.0)


@pytest.mark.parametrize(
    ("distance", "at"), [(1.2, 2.5), pytest.param(2.8, 4.0, marks=pytest.mark.slow)]
)
def test_t1_survives_a_5_n_s_lateral_push(t1_sim, distance, at):
    from bipedlab.sim import TorsoPush

    push = TorsoPush(5.0, at)
    report = t1_walk(t1_sim, distance, push=push)
    assert not report.fell and report.standing_at_end
    # The recovery steps sideways add to the feet's path: it may be a little longer than planned.
    assert 0.95 * distance < report.distance < 1.1 * distance
    # The push happened, at its size: at its end the CoM's sideways momentum exceeds that of the
    # same walk unpushed by at most the impulse (less what the feet's friction took back meanwhile).
    calm = t1_walk(t1_sim, distance).trace
    tr = report.trace
    end = np.searchsorted(tr.time, at + push.duration)

    def momentum(trace):
        return t1_sim.mass * np.gradient(trace.com[:, 1], trace.time)[end]

    assert 0.5 * push.impulse < momentum(tr) - momentum(calm) < push.impulse
