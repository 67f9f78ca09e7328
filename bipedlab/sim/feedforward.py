"""Servo feedforward: the joint torques a planned walk needs, sent through the position servos.

A position servo of gain k_p exerts ``k_p (target - q)`` (clipped to its torque limit), so it tracks
only with an error, ``tau / k_p``, as large as the torque it must produce. For the OP3 (k_p =
21.1 N m/rad, joint damping 1.084 N m s/rad and rotor inertia 0.045 kg m^2 per joint) that error is
several degrees on a stance knee and tens of degrees on a swinging hip, enough to shorten every step
and tilt the torso. The feedforward adds ``tau_ff / k_p`` to each target, with ``tau_ff`` from the
model's inverse dynamics along the plan (MuJoCo's ``mj_inverse`` with contacts off: inertia, Coriolis,
gravity, joint damping, armature), minus what the ground supplies: the 6-D wrench that balances the
floating base, carried by the stance foot in single support and shared between the feet in double
support in proportion to where the planned ZMP lies between them (the least-norm split).

It is computed once per walk from the plan alone (open loop), before the simulation runs.
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np

from bipedlab.lipm.robot_model import require_mujoco
from bipedlab.sim.models import SimModel


def yaw_quaternions(yaw: np.ndarray) -> np.ndarray:
    """Unit quaternions of rotations about z (world up).

    Parameters
    ----------
    yaw : numpy.ndarray
        (n,) angles, rad, positive counter-clockwise seen from above (to the left).

    Returns
    -------
    numpy.ndarray
        (n, 4) quaternions (w, x, y, z), MuJoCo's order.
    """
    half = 0.5 * np.asarray(yaw, dtype=float)
    return np.column_stack([np.cos(half), np.zeros_like(half), np.zeros_like(half), np.sin(half)])


def planned_qpos(
    sim: SimModel, pelvis: np.ndarray, pelvis_yaw: np.ndarray, joint_angles: np.ndarray
) -> np.ndarray:
    """Model configurations of a plan: free base at the pelvis, legs at the planned angles.

    Joints not driven by the plan (arms, head, waist) stay in the standing pose (``sim.rest_qpos``).

    Parameters
    ----------
    sim : SimModel
        The model.
    pelvis : numpy.ndarray
        (n, 3) pelvis origin, world frame, m.
    pelvis_yaw : numpy.ndarray
        (n,) pelvis yaw, rad (the pelvis is level).
    joint_angles : numpy.ndarray
        (n, 12) leg joint angles, rad, in the pattern's convention (converted with ``sim.leg_signs``).

    Returns
    -------
    numpy.ndarray
        (n, nq) configurations.
    """
    n = len(pelvis)
    qpos = np.tile(sim.rest_qpos, (n, 1))
    base = sim.model.jnt_qposadr[sim.model.body_jntadr[sim.torso_body]]
    qpos[:, base : base + 3] = pelvis
    qpos[:, base + 3 : base + 7] = yaw_quaternions(pelvis_yaw)
    qpos[:, sim.leg_qpos] = joint_angles * sim.leg_signs
    return qpos


def foot_weights(
    zmp: np.ndarray, left: np.ndarray, right: np.ndarray, support: np.ndarray
) -> np.ndarray:
    """Share of the weight on the left foot along a plan.

    1 in left single support, 0 in right single support; in double support the ZMP's position
    along the segment from the right to the left ankle, clipped to [0, 1].

    Parameters
    ----------
    zmp : numpy.ndarray
        (n, 2) ZMP, world frame, m.
    left, right : numpy.ndarray
        (n, >= 2) left and right foot positions (x, y first), world frame, m.
    support : numpy.ndarray
        (n,) +1 left, -1 right single support, 0 double support.

    Returns
    -------
    numpy.ndarray
        (n,) share in [0, 1].
    """
    seg = left[:, :2] - right[:, :2]
    along = np.einsum("ij,ij->i", zmp - right[:, :2], seg) / np.maximum(
        np.einsum("ij,ij->i", seg, seg), 1e-12
    )
    share = np.clip(along, 0.0, 1.0)
    return np.where(support > 0, 1.0, np.where(support < 0, 0.0, share))


def servo_feedforward(
    sim: SimModel,
    qpos: np.ndarray,
    dt: float,
    left_share: np.ndarray,
    left_sole: np.ndarray,
    right_sole: np.ndarray,
) -> np.ndarray:
    """Joint torques (n, 12) of the leg actuators along a planned motion, N m (model convention).

    Parameters
    ----------
    sim : SimModel
    qpos : numpy.ndarray
        (n, nq) planned configurations, sampled every ``dt`` (see :func:`planned_qpos`).
    dt : float
        Sample time, s.
    left_share : numpy.ndarray
        (n,) share of the ground wrench on the left foot (:func:`foot_weights`).
    left_sole, right_sole : numpy.ndarray
        (n, 3) points where each foot's wrench acts (the planned sole points), m.

    Returns
    -------
    numpy.ndarray
        (n, 12) torques, N m, in the model's joint convention and the pattern's joint order.
    """
    mujoco = require_mujoco()
    model = sim.model
    with _contacts_off(model):
        return _inverse_dynamics(mujoco, sim, model, qpos, dt, left_share, left_sole, right_sole)


def _inverse_dynamics(mujoco, sim, model, qpos, dt, left_share, left_sole, right_sole):
    data = mujoco.MjData(model)
    n = len(qpos)
    qvel = np.empty((n, model.nv))
    for k in range(n):  # finite differences on the manifold (the base quaternion)
        a, b = max(k - 1, 0), min(k + 1, n - 1)
        mujoco.mj_differentiatePos(model, qvel[k], (b - a) * dt, qpos[a], qpos[b])
    qacc = np.gradient(qvel, dt, axis=0)
    jac_p = np.zeros((3, model.nv))
    jac_r = np.zeros((3, model.nv))
    base_dofs = slice(0, 6)
    left_foot, right_foot = sim.foot_bodies
    torques = np.empty((n, len(sim.legs)))
    for k in range(n):
        data.qpos[:], data.qvel[:], data.qacc[:] = qpos[k], qvel[k], qacc[k]
        mujoco.mj_inverse(model, data)
        needed = data.qfrc_inverse.copy()
        jacobians = []
        for body, point in ((left_foot, left_sole[k]), (right_foot, right_sole[k])):
            mujoco.mj_jac(model, data, jac_p, jac_r, point, body)
            jacobians.append(np.vstack([jac_p, jac_r]))
        w = np.repeat([max(left_share[k], 1e-6), max(1.0 - left_share[k], 1e-6)], 6)
        base = np.hstack([j[:, base_dofs].T for j in jacobians])  # (6, 12): wrenches -> base forces
        wrench = w * (base.T @ np.linalg.solve((base * w) @ base.T, needed[base_dofs]))
        applied = needed - jacobians[0].T @ wrench[:6] - jacobians[1].T @ wrench[6:]
        torques[k] = applied[sim.leg_dofs]
    return torques


@contextmanager
def _contacts_off(model):
    """Contacts and dry friction off while inside: the plan's ground forces are the feet's wrenches.

    The model may be shared (it is cached), so its flags are restored on the way out.
    """
    mujoco = require_mujoco()
    saved = model.opt.disableflags
    model.opt.disableflags = (
        saved
        | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        | int(mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)
    )
    try:
        yield
    finally:
        model.opt.disableflags = saved
