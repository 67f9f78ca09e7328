"""The one sensing module (bipedlab.sim.sensing): contact forces, CoP, support, the base state."""

import mujoco
import numpy as np
import pytest
from sim_marks import requires_op3

from bipedlab.lipm.pattern import plan_walk
from bipedlab.lipm.robots import get_robot
from bipedlab.sim.controller import StartPose
from bipedlab.sim.engine import place_on_floor
from bipedlab.sim.sensing import AIRBORNE, Sensors, support_code
from bipedlab.sim.track import build_track


def _standing(sim, robot_name):
    robot = get_robot(robot_name)
    pattern = plan_walk(robot, distance=0.5)
    track = build_track(pattern, robot, sim, 0.004)
    data = mujoco.MjData(sim.model)
    data.ctrl[sim.held_actuators] = sim.held_targets
    place_on_floor(
        sim, data, StartPose(track.pelvis[0], float(track.pelvis_yaw[0]), track.joint_angles[0])
    )
    for _ in range(500):
        data.ctrl[sim.leg_actuators] = track.settle_targets
        mujoco.mj_step(sim.model, data)
    return data


@pytest.mark.parametrize("name", ["af10", pytest.param("op3", marks=requires_op3)])
def test_a_standing_robot_carries_its_weight_with_the_cop_under_its_com(name, request):
    sim = request.getfixturevalue(f"{name}_sim")
    data = _standing(sim, name)
    sensed = Sensors(sim).read(data, 0.0)
    assert sensed.foot_force.sum() == pytest.approx(sim.mass * 9.81, rel=0.01)
    assert sensed.support == 0 and not sensed.foreign_contact
    np.testing.assert_allclose(sensed.cop, sensed.com[:2], atol=3e-3)
    # Each foot's CoP lies under its own ankle, and the two weighted by their loads are the CoP.
    for side in (0, 1):
        assert np.linalg.norm(sensed.foot_cop[side] - sensed.feet[side, :2]) < 0.05
    weighted = sensed.foot_force @ sensed.foot_cop / sensed.foot_force.sum()
    np.testing.assert_allclose(weighted, sensed.cop, atol=1e-12)
    # The same normal force as MuJoCo's own per-contact decoding.
    force, reference = np.zeros(6), 0.0
    for i in range(data.ncon):
        mujoco.mj_contactForce(sim.model, data, i, force)
        reference += force[0]
    assert sensed.foot_force.sum() == pytest.approx(reference, rel=1e-9)
    # The base's attitude and the joints in the pattern's convention.
    assert abs(sensed.roll) < 0.05 and abs(sensed.pitch) < 0.1 and sensed.tilt < 0.1
    np.testing.assert_allclose(sensed.joint_angles, data.qpos[sim.leg_qpos] * sim.leg_signs, atol=0)


def test_support_has_one_definition():
    assert support_code(True, True) == 0
    assert support_code(True, False) == 1
    assert support_code(False, True) == -1
    assert support_code(False, False) == AIRBORNE


def test_a_robot_in_the_air_is_airborne(af10_sim):
    data = mujoco.MjData(af10_sim.model)
    mujoco.mj_forward(af10_sim.model, data)
    data.qpos[2] += 1.0
    mujoco.mj_forward(af10_sim.model, data)
    sensed = Sensors(af10_sim).read(data, 0.0)
    assert sensed.support == AIRBORNE and sensed.foot_force.sum() == 0
    assert np.all(np.isnan(sensed.cop)) and not sensed.foreign_contact
