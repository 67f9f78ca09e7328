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

A planned walk computes it once from the plan (:func:`servo_feedforward`), before the simulation
runs; walking on command computes it every tick for the commanded pose (:class:`InverseDynamics`).
"""

from __future__ import annotations

import copy
import math

import numpy as np

from bipedlab.lipm.robot_model import require_mujoco
from bipedlab.sim.models import SimModel
from bipedlab.spatial import yaw_quaternions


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


def left_share(zmp, left, right, support: int) -> float:
    """:func:`foot_weights` at one instant, in floats (a control tick's).

    Parameters
    ----------
    zmp : sequence of float
        (x, y) ZMP, world frame, m.
    left, right : sequence of float
        Foot positions (x, y first), world frame, m.
    support : int
        +1 left, -1 right single support, 0 double support.

    Returns
    -------
    float
        Share of the weight on the left foot, in [0, 1].
    """
    if support:
        return 1.0 if support > 0 else 0.0
    sx, sy = left[0] - right[0], left[1] - right[1]
    along = ((zmp[0] - right[0]) * sx + (zmp[1] - right[1]) * sy) / max(sx * sx + sy * sy, 1e-12)
    return min(max(along, 0.0), 1.0)


JOINT_DAMPING = 1e-3
"""Damping of the least-squares solve for the legs' joint motion (:meth:`InverseDynamics.motion_torques`),
m or rad."""


class InverseDynamics:
    """The leg torques of a motion less the ground's wrench, one configuration at a time.

    Holds a copy of the model with contacts and dry friction disabled (the plan's ground forces
    are the feet's wrenches, not contacts) and one ``MjData``, made once: a control loop calls
    :meth:`torques` (or :meth:`pose_torques`) every tick.

    Parameters
    ----------
    sim : SimModel
    """

    def __init__(self, sim: SimModel):
        mujoco = require_mujoco()
        self._mujoco = mujoco
        self.sim = sim
        model = copy.copy(sim.model)
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(
            mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
        )
        self.model = model
        self.data = mujoco.MjData(model)
        # the feet's Jacobians stacked: left linear, left angular, right linear, right angular
        self._jac = np.zeros((12, model.nv))
        self._jac_views = [
            (self._jac[6 * i : 6 * i + 3], self._jac[6 * i + 3 : 6 * i + 6]) for i in range(2)
        ]
        self._weights = np.zeros(12)
        self._normal = np.zeros((6, 6))
        self._multiplier = np.zeros(6)
        self._dofs = sim.leg_dofs
        self._feet = sim.foot_bodies
        self._base_q = int(model.jnt_qposadr[model.body_jntadr[sim.torso_body]])
        self._base_v = int(model.body_dofadr[sim.torso_body])
        self._leg_qpos = sim.leg_qpos
        self._leg_signs = sim.leg_signs
        self._rest = sim.rest_qpos.copy()
        self._damping = JOINT_DAMPING**2 * np.eye(6)
        self._weighted = np.zeros((12, 6))

    def torques(self, qpos, qvel, qacc, left_share: float, left_sole, right_sole) -> np.ndarray:
        """(12,) leg torques, model convention, N m.

        ``M qacc + C qvel + g`` (MuJoCo's inverse dynamics, with armature and joint damping) less
        the 6-D wrenches at the soles that balance the floating base: all on the stance foot in
        single support (``left_share`` 1 or 0), shared in proportion to ``left_share`` in double
        support (the least-norm split weighted by the shares).

        Parameters
        ----------
        qpos : array_like
            (nq,) configuration.
        qvel, qacc : array_like
            (nv,) velocity and acceleration.
        left_share : float
            Share of the ground wrench on the left foot, in [0, 1].
        left_sole, right_sole : array_like
            (3,) points where each foot's wrench acts, m.
        """
        data = self.data
        data.qpos[:], data.qvel[:], data.qacc[:] = qpos, qvel, qacc
        return self._less_ground(left_share, left_sole, right_sole)

    def pose_torques(
        self,
        pelvis,
        yaw: float,
        joint_angles,
        base_velocity,
        base_acceleration,
        left_share: float,
        left_sole,
        right_sole,
    ) -> np.ndarray:
        """:meth:`torques` of one pose of a plan (:func:`planned_qpos`'s configuration: the level
        pelvis at ``pelvis`` (3,) turned by ``yaw`` (rad), the legs at ``joint_angles`` (12,) in
        the pattern's convention, the other joints at rest) with the base moving horizontally at
        ``base_velocity`` (2,) m/s and accelerating at ``base_acceleration`` (2,) m/s^2, the
        joints held still; written straight into the ``MjData`` (a control tick's cost)."""
        data, b, v = self.data, self._base_q, self._base_v
        qpos = data.qpos
        qpos[:] = self._rest
        qpos[b : b + 3] = pelvis
        half = 0.5 * yaw
        qpos[b + 3 : b + 7] = (math.cos(half), 0.0, 0.0, math.sin(half))
        qpos[self._leg_qpos] = joint_angles * self._leg_signs
        data.qvel[:] = 0.0
        data.qvel[v : v + 2] = base_velocity
        data.qacc[:] = 0.0
        data.qacc[v : v + 2] = base_acceleration
        return self._less_ground(left_share, left_sole, right_sole)

    def motion_torques(self, swing: int, sole_velocity, sole_acceleration) -> np.ndarray:
        """:meth:`pose_torques` of the pose and base motion of the last call to it, with the legs
        moving as the plan moves the soles: the stance sole still on the floor, the ``swing`` sole
        (+1 left, -1 right) at ``sole_velocity`` and ``sole_acceleration`` (world (x, y, z, yaw
        rate) and its derivative).

        Each leg's joint velocities solve ``J_leg q'_leg = v_sole - J_base v_base`` (the sole
        point's 6-D Jacobians of that call, the yaw rate about the world z), the accelerations
        likewise, less the velocity product ``J' q'`` (left out: a swing's centripetal terms are
        small against its accelerations at the speeds a servo follows); damped least squares
        (:data:`JOINT_DAMPING`) keeps a straight knee's singular Jacobian finite. The positions
        are those of the last call, so only MuJoCo's velocity and acceleration stages run again.
        """
        mujoco, model, data = self._mujoco, self.model, self.data
        v, dofs = self._base_v, self._dofs
        qvel, qacc = data.qvel, data.qacc
        base_v, base_a = qvel[v : v + 6].copy(), qacc[v : v + 6].copy()
        for leg in (0, 1):
            rows = self._jac[6 * leg : 6 * leg + 6]
            cols = dofs[6 * leg : 6 * leg + 6]
            j_leg = rows[:, cols]
            j_base = rows[:, v : v + 6]
            want_v, want_a = -(j_base @ base_v), -(j_base @ base_a)
            if swing == (1 if leg == 0 else -1):
                want_v[[0, 1, 2, 5]] += sole_velocity
                want_a[[0, 1, 2, 5]] += sole_acceleration
            normal = j_leg.T @ j_leg + self._damping
            mujoco.mju_cholFactor(normal, 0.0)
            out = np.empty(6)
            mujoco.mju_cholSolve(out, normal, j_leg.T @ want_v)
            qvel[cols] = out
            mujoco.mju_cholSolve(out, normal, j_leg.T @ want_a)
            qacc[cols] = out
        mujoco.mj_inverseSkip(model, data, int(mujoco.mjtStage.mjSTAGE_POS), 1)
        return self._split(data.qfrc_inverse)

    def _less_ground(self, left_share: float, left_sole, right_sole) -> np.ndarray:
        """Inverse dynamics at the state in ``self.data``, less the soles' wrenches (:meth:`torques`).

        The split: f = W B (B^T W B)^-1 tau_b, with B (12, 6) the two feet's Jacobians on the
        base's six dofs stacked, W = diag(w_left I6, w_right I6) and tau_b the base's generalised
        force: the least-norm split weighted by the shares. B^T W B is symmetric positive definite
        (each foot's 6x6 block is invertible), so a Cholesky factorisation solves it (kept for
        :meth:`motion_torques` at the same pose).
        """
        mujoco, model, data = self._mujoco, self.model, self.data
        mujoco.mj_inverse(model, data)
        for body, point, (jac_p, jac_r) in zip(
            self._feet, (left_sole, right_sole), self._jac_views
        ):
            mujoco.mj_jac(model, data, jac_p, jac_r, point, body)
        v = self._base_v
        weights = self._weights
        weights[:6] = max(left_share, 1e-6)
        weights[6:] = max(1.0 - left_share, 1e-6)
        base = self._jac[:, v : v + 6]
        self._weighted = base * weights[:, None]
        normal = self._normal
        np.matmul(base.T, self._weighted, out=normal)
        mujoco.mju_cholFactor(normal, 0.0)
        return self._split(data.qfrc_inverse)

    def _split(self, needed: np.ndarray) -> np.ndarray:
        """The leg torques of ``needed`` (nv,) less the ground wrench, by the factorised split."""
        v = self._base_v
        self._mujoco.mju_cholSolve(self._multiplier, self._normal, needed[v : v + 6])
        wrench = self._weighted @ self._multiplier
        return (needed - wrench @ self._jac)[self._dofs]


def servo_feedforward(
    sim: SimModel,
    qpos: np.ndarray,
    dt: float,
    left_share: np.ndarray,
    left_sole: np.ndarray,
    right_sole: np.ndarray,
) -> np.ndarray:
    """Joint torques (n, 12) of the leg actuators along a planned motion, N m (model convention).

    Velocities and accelerations by finite differences along the plan (on the manifold: the base's
    quaternion), then :meth:`InverseDynamics.torques` at every sample.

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
    inverse = InverseDynamics(sim)
    n = len(qpos)
    qvel = np.empty((n, sim.model.nv))
    for k in range(n):
        a, b = max(k - 1, 0), min(k + 1, n - 1)
        mujoco.mj_differentiatePos(sim.model, qvel[k], (b - a) * dt, qpos[a], qpos[b])
    qacc = np.gradient(qvel, dt, axis=0)
    return np.array(
        [
            inverse.torques(qpos[k], qvel[k], qacc[k], left_share[k], left_sole[k], right_sole[k])
            for k in range(n)
        ]
    )
