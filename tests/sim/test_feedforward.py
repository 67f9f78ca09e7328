"""The servo feedforward's inverse dynamics: the ground's wrench balances the floating base and is the
least-norm split (against a pseudo-inverse), one control tick's pose path against the plan's batch
path, and the commanded walk's feedforward against the batch functions on the poses of a walk."""

import dataclasses
import math

import mujoco
import numpy as np

from bipedlab.lipm.kinematics import pelvis_position
from bipedlab.lipm.profile import robot_profile
from bipedlab.sim import command_walk
from bipedlab.sim.command_walk import constant_command, simulate_command_walk
from bipedlab.sim.feedforward import InverseDynamics, foot_weights, left_share, planned_qpos
from bipedlab.spatial import mean_yaw


def _random_state(sim, rng):
    """A configuration near standing (base moved and turned), a velocity and an acceleration."""
    qpos = sim.standing_qpos.copy()
    base = sim.model.jnt_qposadr[sim.model.body_jntadr[sim.torso_body]]
    qpos[base : base + 3] += rng.normal(scale=0.05, size=3)
    quat = np.array([1.0, *rng.normal(scale=0.1, size=3)])
    qpos[base + 3 : base + 7] = quat / np.linalg.norm(quat)
    qpos[sim.leg_qpos] += rng.normal(scale=0.2, size=12)
    nv = sim.model.nv
    return qpos, rng.normal(scale=0.5, size=nv), rng.normal(scale=3.0, size=nv)


def _reference_torques(inverse, qpos, qvel, qacc, share, left, right):
    """The same torques computed apart: the wrench split as the least-norm solution of the
    weighted base balance by a pseudo-inverse."""
    model = inverse.model  # contacts and dry friction off
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.qacc[:] = qpos, qvel, qacc
    mujoco.mj_inverse(model, data)
    needed = data.qfrc_inverse.copy()
    jac = []
    for body, point in zip(inverse.sim.foot_bodies, (left, right)):
        jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jac(model, data, jp, jr, point, body)
        jac.append(np.vstack([jp, jr]))
    jac = np.vstack(jac)  # (12, nv)
    v = int(model.body_dofadr[inverse.sim.torso_body])
    sqrt_w = np.sqrt(np.repeat([max(share, 1e-6), max(1 - share, 1e-6)], 6))
    # minimise |W^-1/2 f| subject to B^T f = tau_base: f = W^1/2 pinv(B^T W^1/2) tau_base
    wrench = sqrt_w * (np.linalg.pinv(jac[:, v : v + 6].T * sqrt_w) @ needed[v : v + 6])
    applied = needed - jac.T @ wrench
    return applied, v


def test_the_ground_wrench_balances_the_base_as_the_least_norm_split(af10_sim):
    inverse = InverseDynamics(af10_sim)
    rng = np.random.default_rng(3)
    for share in (1.0, 0.0, 0.3, 0.77):
        qpos, qvel, qacc = _random_state(af10_sim, rng)
        left, right = rng.normal(scale=0.1, size=(2, 3)) + [0.0, 0.0, 0.05]
        tau = inverse.torques(qpos, qvel, qacc, share, left, right)
        applied, v = _reference_torques(inverse, qpos, qvel, qacc, share, left, right)
        np.testing.assert_allclose(applied[v : v + 6], 0.0, atol=1e-9)  # the base is balanced
        np.testing.assert_allclose(tau, applied[af10_sim.leg_dofs], rtol=0, atol=1e-9)


def test_a_ticks_pose_is_the_plans_configuration(af10_sim):
    inverse = InverseDynamics(af10_sim)
    rng = np.random.default_rng(4)
    nv = af10_sim.model.nv
    v = int(af10_sim.model.body_dofadr[af10_sim.torso_body])
    for _ in range(5):
        pelvis, yaw = rng.normal(scale=0.1, size=3) + [0, 0, 0.5], rng.uniform(-3, 3)
        q = rng.normal(scale=0.3, size=12)
        vel, acc = rng.normal(size=2), rng.normal(size=2)
        share = rng.uniform()
        left, right = rng.normal(scale=0.1, size=(2, 3))
        qpos = planned_qpos(af10_sim, pelvis[None], np.array([yaw]), q[None])[0]
        qvel, qacc = np.zeros(nv), np.zeros(nv)
        qvel[v : v + 2], qacc[v : v + 2] = vel, acc
        expected = inverse.torques(qpos, qvel, qacc, share, left, right)
        got = inverse.pose_torques(tuple(pelvis), yaw, q, tuple(vel), acc, share, left, right)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def test_moving_legs_move_the_soles_as_asked(op3_sim):
    """motion_torques: the joint velocities and accelerations it solves for move the swing sole
    as asked and keep the stance sole still (its Jacobians, evaluated apart), and the torques are
    the inverse dynamics of that motion; no motion asked: pose_torques."""
    sim = op3_sim  # knees bent standing: a well-conditioned leg Jacobian
    inverse = InverseDynamics(sim)
    model = inverse.model
    rng = np.random.default_rng(7)
    v = int(model.body_dofadr[sim.torso_body])
    for swing in (1, -1):
        base = sim.model.jnt_qposadr[sim.model.body_jntadr[sim.torso_body]]
        pelvis, yaw = tuple(sim.standing_qpos[base : base + 3]), 0.3
        q = np.array(sim.standing_qpos[sim.leg_qpos]) * sim.leg_signs + rng.normal(0, 0.05, 12)
        vel, acc = rng.normal(size=2) * 0.2, rng.normal(size=2)
        qpos = planned_qpos(sim, np.array([pelvis]), np.array([yaw]), q[None])[0]
        data = mujoco.MjData(model)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        soles = [data.xpos[b] + rng.normal(0, 0.01, 3) for b in sim.foot_bodies]
        sole_v, sole_a = rng.normal(size=4) * 0.3, rng.normal(size=4) * 2.0
        share = 0.0 if swing > 0 else 1.0
        inverse.pose_torques(pelvis, yaw, q, vel, acc, share, *soles)
        got = inverse.motion_torques(swing, sole_v, sole_a)
        qvel, qacc = inverse.data.qvel.copy(), inverse.data.qacc.copy()
        mujoco.mj_comPos(model, data)
        for leg, body in enumerate(sim.foot_bodies):
            jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
            mujoco.mj_jac(model, data, jp, jr, soles[leg], body)
            moved_v = np.concatenate([jp @ qvel, jr @ qvel])
            moved_a = np.concatenate([jp @ qacc, jr @ qacc])
            want_v, want_a = np.zeros(6), np.zeros(6)
            if swing == (1 if leg == 0 else -1):
                want_v[[0, 1, 2, 5]], want_a[[0, 1, 2, 5]] = sole_v, sole_a
            # the damped solve leaves an error of the order of the damping squared
            np.testing.assert_allclose(moved_v, want_v, atol=2e-3)
            np.testing.assert_allclose(moved_a, want_a, atol=2e-2)
        np.testing.assert_allclose(
            got, inverse.torques(qpos, qvel, qacc, share, *soles), rtol=0, atol=1e-9
        )
        assert np.allclose(qvel[v : v + 2], vel) and np.allclose(qacc[v : v + 2], acc)
    # no sole moves and the base still: the pose's torques
    still = inverse.pose_torques(pelvis, yaw, q, (0, 0), (0, 0), 0.5, *soles)
    np.testing.assert_allclose(
        inverse.motion_torques(0, np.zeros(4), np.zeros(4)), still, atol=1e-9
    )


def test_left_share_is_foot_weights_at_one_instant():
    rng = np.random.default_rng(5)
    zmp, left, right = rng.normal(scale=0.1, size=(3, 50, 2))
    support = rng.integers(-1, 2, 50)
    batch = foot_weights(zmp, left, right, support)
    one = [left_share(z, lf, rf, int(s)) for z, lf, rf, s in zip(zmp, left, right, support)]
    np.testing.assert_allclose(one, batch, rtol=0, atol=1e-15)
    assert left_share((0.0, 0.0), (1.0, 1.0), (1.0, 1.0), 0) == 0.0  # feet together


def test_the_commanded_feedforward_is_the_batch_path_along_a_walk(op3_sim, monkeypatch):
    """Every tick of a short walk: the tick's feedforward against pelvis_position, planned_qpos,
    foot_weights and InverseDynamics.torques on the same controller state."""
    feedforward = command_walk.CommandedWalk._feedforward
    worst, ticks, double = [0.0], [0], [0]

    def checked(self, q):
        got = feedforward(self, q)
        ctrl, sim = self.ctrl, self.sim
        left, right = ctrl.foot_references()
        yaw = mean_yaw(left[3], right[3])
        com = np.array([[ctrl.com[0], ctrl.com[1], ctrl.com_height]])
        pelvis = pelvis_position(self.robot, com, np.array([yaw]))
        qpos = planned_qpos(sim, pelvis, np.array([yaw]), q[None])[0]
        qvel, qacc = np.zeros(sim.model.nv), np.zeros(sim.model.nv)
        v = int(sim.model.body_dofadr[sim.torso_body])
        qvel[v : v + 2] = ctrl.vel
        qacc[v : v + 2] = ctrl.omega**2 * (np.asarray(ctrl.com) - ctrl.zmp)
        support = np.array([ctrl.support])
        share = float(foot_weights(np.array([ctrl.zmp]), left[None], right[None], support)[0])
        expected = self.inverse.torques(qpos, qvel, qacc, share, left[:3], right[:3])
        worst[0] = max(worst[0], float(np.abs(got - expected * sim.leg_signs).max()))
        ticks[0] += 1
        double[0] += ctrl.support == 0 and 0.0 < share < 1.0
        return got

    monkeypatch.setattr(command_walk.CommandedWalk, "_feedforward", checked)
    # the pose's feedforward alone (the motion's share is tested by the sole motion above)
    profile = robot_profile("op3")
    profile = dataclasses.replace(
        profile, servos=dataclasses.replace(profile.servos, motion_share=0.0)
    )
    report = simulate_command_walk(
        "op3",
        constant_command(0.2, 0.0, 0.0, 0.8),
        op3_sim,
        profile,
        settle_time=0.2,
        stop_time=0.3,
    )
    assert not report.fell and ticks[0] > 200 and double[0] > 10
    assert worst[0] < 1e-9
    assert math.isfinite(report.mean_speed)
