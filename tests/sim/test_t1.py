"""The Booster T1 in MuJoCo: read from its MJCF, it needs bipedlab's balance feedback to stand."""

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
