"""A walking pattern resampled at the simulation's control rate, with its servo targets.

Everything the control loop reads at tick k is precomputed here as an array row, so that the loop
itself only indexes: the pattern's quantities (linearly interpolated between pattern samples), the
position-servo targets in the model's convention (the pattern's joint angles plus the servo
feedforward of :mod:`bipedlab.sim.feedforward`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bipedlab.lipm.kinematics import pelvis_position
from bipedlab.lipm.pattern import WalkPattern
from bipedlab.lipm.robots import Robot
from bipedlab.sim.feedforward import foot_weights, planned_qpos, servo_feedforward
from bipedlab.sim.models import SimModel


@dataclass(frozen=True, eq=False)
class ControlTrack:
    """The pattern at control ticks ``time[k] = k * dt`` (arrays with n rows).

    Attributes
    ----------
    dt : float
        Control period, s.
    time : numpy.ndarray
        (n,) s.
    joint_angles : numpy.ndarray
        (n, 12) planned joint angles, pattern convention, rad.
    targets : numpy.ndarray
        (n, 12) servo targets, model convention, rad (joint angles plus feedforward).
    feedforward : numpy.ndarray
        (n, 12) feedforward torques, model convention, N m.
    com, com_velocity : numpy.ndarray
        (n, 3) planned CoM, m and m/s.
    zmp : numpy.ndarray
        (n, 2) planned ZMP, m.
    left_foot, right_foot : numpy.ndarray
        (n, 4) planned sole poses (x, y, z, yaw).
    support : numpy.ndarray
        (n,) +1 left, -1 right, 0 double support.
    pelvis, pelvis_yaw : numpy.ndarray
        (n, 3) planned pelvis origin, m, and (n,) its yaw, rad.
    left_share : numpy.ndarray
        (n,) planned share of the weight on the left foot.
    walk_end : float
        When the planned motion ends (the ZMP at its final rest), s.
    settle_targets : numpy.ndarray
        (12,) servo targets while standing still in the first pose before the walk: its joint
        angles plus the feedforward of standing there at rest with the weight shared as the CoM
        lies between the feet (the plan's first sample may already load one foot to start the
        CoM moving, which held for the settling time would push the robot over).
    """

    dt: float
    time: np.ndarray
    joint_angles: np.ndarray
    targets: np.ndarray
    feedforward: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    zmp: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    support: np.ndarray
    pelvis: np.ndarray
    pelvis_yaw: np.ndarray
    left_share: np.ndarray
    walk_end: float
    settle_targets: np.ndarray

    @property
    def n_ticks(self) -> int:
        """Number of control ticks."""
        return len(self.time)

    def support_point(self, k) -> np.ndarray:
        """Planned support point at control tick(s) ``k``.

        The stance ankle in single support; in double support the two ankles weighted by the left
        foot's load share.

        Parameters
        ----------
        k : int or array_like
            Tick index or indices.

        Returns
        -------
        numpy.ndarray
            (2,) or (len(k), 2) point, world frame, m.
        """
        s = self.left_share[k][..., None]
        return s * self.left_foot[k, :2] + (1.0 - s) * self.right_foot[k, :2]


def _resample(t_new: np.ndarray, t: np.ndarray, values: np.ndarray) -> np.ndarray:
    flat = values.reshape(len(t), -1)
    out = np.column_stack([np.interp(t_new, t, flat[:, j]) for j in range(flat.shape[1])])
    return out.reshape((len(t_new),) + values.shape[1:])


def _unwrapped(yaw: np.ndarray) -> np.ndarray:
    return np.unwrap(np.asarray(yaw, dtype=float))


def walk_end_time(pattern: WalkPattern) -> float:
    """When the planned ZMP comes to rest between the final feet (then the robot stands).

    Parameters
    ----------
    pattern : WalkPattern
        The plan.

    Returns
    -------
    float
        :attr:`WalkPattern.walk_duration`, s.
    """
    return pattern.walk_duration


def build_track(
    pattern: WalkPattern, robot: Robot, sim: SimModel, dt: float, feedforward: bool = True
) -> ControlTrack:
    """Resample ``pattern`` every ``dt`` seconds and compute the servo targets.

    Parameters
    ----------
    pattern : WalkPattern
    robot : Robot
        The robot the pattern was planned for.
    sim : SimModel
        Its MuJoCo model.
    dt : float
        Control period, s (a multiple of the physics time step).
    feedforward : bool
        Add the inverse-dynamics servo feedforward to the targets.

    Returns
    -------
    ControlTrack
        The pattern at the control ticks with its servo targets (model convention, rad): the
        joint angles plus, with ``feedforward``, the servo feedforward.
    """
    t = pattern.time
    n = int(np.floor(t[-1] / dt + 1e-9)) + 1
    time = np.arange(n) * dt
    # Support is a phase label: take it from the pattern sample at or before each tick.
    idx = np.clip(np.searchsorted(t, time + 1e-9, side="right") - 1, 0, len(t) - 1)
    left = _resample(
        time, t, np.column_stack([pattern.left_foot[:, :3], _unwrapped(pattern.left_foot[:, 3])])
    )
    right = _resample(
        time, t, np.column_stack([pattern.right_foot[:, :3], _unwrapped(pattern.right_foot[:, 3])])
    )
    pelvis_yaw = _resample(time, t, _unwrapped(pattern.pelvis_yaw))
    com = _resample(time, t, pattern.com)
    zmp = _resample(time, t, pattern.zmp)
    support = pattern.support[idx]
    joints = _resample(time, t, pattern.joint_angles)
    pelvis = pelvis_position(robot, com, pelvis_yaw)
    share = foot_weights(zmp, left, right, support)
    settle = joints[0] * sim.leg_signs
    if feedforward:
        qpos = planned_qpos(sim, pelvis, pelvis_yaw, joints)
        sole = lambda f: f[:, :3]  # noqa: E731  (the sole point: the wrench's point of action)
        torque = servo_feedforward(sim, qpos, dt, share, sole(left), sole(right))
        rest = foot_weights(com[:1, :2], left[:1], right[:1], np.zeros(1))
        still = servo_feedforward(
            sim,
            np.repeat(qpos[:1], 2, 0),
            dt,
            np.repeat(rest, 2),
            sole(left[:1].repeat(2, 0)),
            sole(right[:1].repeat(2, 0)),
        )
        settle = settle + still[0] / sim.leg_kp
    else:
        torque = np.zeros_like(joints)
    targets = joints * sim.leg_signs + torque / sim.leg_kp
    return ControlTrack(
        dt,
        time,
        joints,
        targets,
        torque,
        com,
        _resample(time, t, pattern.com_velocity),
        zmp,
        left,
        right,
        support,
        pelvis,
        pelvis_yaw,
        share,
        walk_end_time(pattern),
        settle,
    )
