"""The MuJoCo models: the generated AF10, the OP3 on disk, and the joint mapping to patterns."""

import mujoco
import numpy as np
import pytest
from sim_marks import requires_op3

from bipedlab.errors import ModelNotFoundError
from bipedlab.lipm.kinematics import LEFT, RIGHT, leg_fk
from bipedlab.lipm.robot_model import BUILTIN_MODELS, find_model_file
from bipedlab.lipm.robots import get_robot
from bipedlab.sim import af10_mjcf
from bipedlab.sim.feedforward import planned_qpos
from bipedlab.sim.models import load_sim_model


def test_af10_mjcf_has_80_percent_of_its_mass_in_the_upper_body(af10_sim):
    model = af10_sim.model
    torso = af10_sim.torso_body
    upper = model.body_mass[torso]
    assert af10_sim.mass == pytest.approx(af10_mjcf.TOTAL_MASS)
    assert upper / af10_sim.mass == pytest.approx(0.8)
    assert np.all(model.body_inertia[1:] > 0)  # every link has an inertia from its geom
    kp = model.actuator_gainprm[af10_sim.leg_actuators, 0]
    np.testing.assert_allclose(kp, af10_mjcf.SERVO_KP)
    np.testing.assert_allclose(af10_sim.torque_limits()[:, 1], af10_mjcf.SERVO_TORQUE)
    assert len(af10_sim.held_actuators) == 0  # the arms are part of the rigid upper body


def test_af10_standing_com_is_where_the_lipm_puts_it(af10_sim):
    robot = get_robot("af10")
    data = mujoco.MjData(af10_sim.model)
    pelvis_height = robot.gait.com_height - robot.com_offset[2]
    from bipedlab.lipm.kinematics import solve_leg_ik

    q = np.concatenate(
        [
            solve_leg_ik(robot, s, [0, s * robot.hip_yaw_origin[1], -pelvis_height])
            for s in (LEFT, RIGHT)
        ]
    )
    data.qpos[:] = planned_qpos(af10_sim, np.array([[0, 0, pelvis_height]]), np.zeros(1), q[None])[
        0
    ]
    mujoco.mj_kinematics(af10_sim.model, data)
    mujoco.mj_comPos(af10_sim.model, data)
    com = data.subtree_com[af10_sim.torso_body] - data.xpos[af10_sim.torso_body]
    np.testing.assert_allclose(com, robot.com_offset, atol=1e-6)  # MJCF numbers: 6 digits
    soles = af10_sim.ankle_positions(data)[:, 2] - af10_sim.sole_depth
    np.testing.assert_allclose(soles, 0.0, atol=1e-9)  # the soles on the floor


@pytest.mark.parametrize("name", ["af10", pytest.param("op3", marks=requires_op3)])
def test_mujoco_feet_follow_the_pattern_kinematics(name, request):
    """Driving the model's joints with pattern angles puts the soles where leg_fk says."""
    sim = request.getfixturevalue(f"{name}_sim")
    robot = get_robot(name)
    rng = np.random.default_rng(3)
    data = mujoco.MjData(sim.model)
    for _ in range(5):
        q = np.column_stack(
            [
                rng.uniform(lo, hi)
                for lo, hi in zip(
                    np.array(robot.joint_lower) * 0.4, np.array(robot.joint_upper) * 0.4
                )
            ]
        )
        data.qpos[:] = planned_qpos(sim, np.zeros((1, 3)), np.zeros(1), q)[0]
        mujoco.mj_kinematics(sim.model, data)
        ankles = sim.ankle_positions(data)
        for side, i, cols in ((LEFT, 0, slice(0, 6)), (RIGHT, 1, slice(6, 12))):
            sole, rot = leg_fk(robot, side, q[0, cols])
            np.testing.assert_allclose(ankles[i], sole + rot[:, 2] * robot.ankle_height, atol=2e-4)
            foot = sim.foot_bodies[i]
            np.testing.assert_allclose(data.xmat[foot].reshape(3, 3), rot, atol=1e-9)


@requires_op3
def test_op3_model_maps_every_leg_joint_by_name(op3_sim):
    robot = get_robot("op3")
    assert [j.name for j in op3_sim.legs] == list(robot.joint_names)
    names = [op3_sim.model.actuator(j.actuator).name for j in op3_sim.legs]
    assert names == [n + "_act" for n in robot.joint_names]
    assert np.all(op3_sim.leg_signs == 1.0)  # the pattern already uses the MJCF's axes
    assert len(op3_sim.held_actuators) == 8  # head and arms
    assert op3_sim.mass == pytest.approx(3.147, abs=1e-3)
    assert op3_sim.sole_depth == pytest.approx(robot.ankle_height, abs=1e-6)
    np.testing.assert_allclose(op3_sim.torque_limits(), [[-5, 5]] * 12)


def test_model_search_order_and_errors(tmp_path, monkeypatch):
    env = BUILTIN_MODELS["op3"].env_var
    with pytest.raises(ModelNotFoundError, match="does not exist"):
        get_robot(tmp_path / "nope.xml")
    monkeypatch.setenv(env, str(tmp_path / "missing.xml"))
    with pytest.raises(ModelNotFoundError, match=env):
        find_model_file("op3")
    scene = tmp_path / "scene.xml"
    scene.write_text("<mujoco/>")
    monkeypatch.setenv(env, str(scene))
    assert find_model_file("op3") == scene
    monkeypatch.delenv(env)
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(ModelNotFoundError, match="cannot load"):
        load_sim_model(get_robot("af10"), bad)
    with pytest.raises(ModelNotFoundError, match="no body named"):
        load_sim_model(get_robot("af10"), scene)


def test_missing_builtin_model_says_how_to_get_it(monkeypatch):
    import sys

    from bipedlab.lipm import robot_model

    monkeypatch.setattr(robot_model, "find_model_file", lambda name: None)
    monkeypatch.setitem(sys.modules, "mujoco_menagerie", None)  # import fails
    with pytest.raises(ModelNotFoundError, match="robot.*BIPEDLAB_T1_XML.*mujoco-menagerie"):
        robot_model.load_builtin("t1")


def test_a_generated_robot_without_a_model_is_an_error():
    import dataclasses

    with pytest.raises(ModelNotFoundError, match="no model file"):
        load_sim_model(dataclasses.replace(get_robot("af10"), name="asimo"))
