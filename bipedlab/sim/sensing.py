"""What a robot's sensors give, read from MuJoCo once per control tick: :class:`Sensors`.

One reader for every loop and every controller (a real robot: IMU, joint encoders, foot
force/torque sensors):

* **base**: the floating base's position, attitude (roll, pitch, yaw: intrinsic z-y-x) and angular
  velocity in its own frame (the IMU's gyro);
* **CoM**: the whole body's centre of mass and its velocity (``subtree_com``/``subtree_linvel``);
* **feet**: the ankle centres (the pattern's foot points) and headings;
* **contact**: per foot the normal force and the centre of pressure of its contacts with the floor,
  and the CoP of both; whether the floor touches anything but the feet and the bodies that carry
  them (a fall). The normal force of a contact is MuJoCo's own (``mj_contactForce``, any cone);
* **support**, with one definition: a foot is *on the ground* when it carries at least
  :data:`CONTACT_LOAD` of the robot's weight; the support is +1 (left only), -1 (right only), 0 (both)
  or :data:`AIRBORNE`;
* **joints**: the 12 leg joints' angles, speeds and actuator torques in the pattern's convention.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bipedlab.lipm.pendulum import GRAVITY
from bipedlab.lipm.robot_model import require_mujoco
from bipedlab.sim.models import SimModel
from bipedlab.spatial import rpy

CONTACT_LOAD = 0.05
"""Share of the robot's weight from which a foot counts as on the ground."""

AIRBORNE = 2
"""Support code when neither foot is on the ground."""

__all__ = ["AIRBORNE", "CONTACT_LOAD", "Measurement", "Sensors", "support_code"]


def support_code(left_on: bool, right_on: bool) -> int:
    """+1 left only, -1 right only, 0 both feet on the ground, :data:`AIRBORNE` neither."""
    if left_on:
        return 0 if right_on else 1
    return -1 if right_on else AIRBORNE


@dataclass(frozen=True, eq=False)
class Measurement:
    """One tick's sensor readings (world frame, SI units, angles in rad).

    Attributes
    ----------
    time : float
        s.
    com, com_velocity : numpy.ndarray
        (3,) whole-body CoM and its velocity, m and m/s.
    base_position : numpy.ndarray
        (3,) the floating base's origin, m.
    roll, pitch, yaw : float
        The base's attitude (intrinsic z-y-x), rad.
    base_rate : numpy.ndarray
        (3,) the base's angular velocity in its own frame (a gyro), rad/s.
    feet : numpy.ndarray
        (2, 3) left and right ankle centres, m.
    feet_yaw : numpy.ndarray
        (2,) left and right foot headings, rad.
    foot_force : numpy.ndarray
        (2,) normal force on the left and right foot, N.
    foot_cop : numpy.ndarray
        (2, 2) each foot's centre of pressure (x, y), m (NaN when the foot carries no load).
    cop : numpy.ndarray
        (2,) centre of pressure of both feet, m (NaN without load).
    support : int
        +1 left, -1 right, 0 both feet on the ground, :data:`AIRBORNE` (:func:`support_code`).
    foreign_contact : bool
        Something other than the feet (and the bodies carrying them) touches the floor.
    joint_angles, joint_velocities, joint_torques : numpy.ndarray
        (12,) the leg joints in the pattern's order and convention: rad, rad/s, N m.
    """

    time: float
    com: np.ndarray
    com_velocity: np.ndarray
    base_position: np.ndarray
    roll: float
    pitch: float
    yaw: float
    base_rate: np.ndarray
    feet: np.ndarray
    feet_yaw: np.ndarray
    foot_force: np.ndarray
    foot_cop: np.ndarray
    cop: np.ndarray
    support: int
    foreign_contact: bool
    joint_angles: np.ndarray
    joint_velocities: np.ndarray
    joint_torques: np.ndarray

    @property
    def tilt(self) -> float:
        """Angle between the base's z axis and the vertical, rad."""
        return math.acos(max(-1.0, min(1.0, math.cos(self.roll) * math.cos(self.pitch))))

    @property
    def on_ground(self) -> tuple[bool, bool]:
        """Whether the left and the right foot is on the ground (:data:`CONTACT_LOAD`)."""
        return self.support in (0, 1), self.support in (0, -1)


class Sensors:
    """Reads a :class:`Measurement` from an ``MjData`` of ``sim`` (lookups resolved once).

    Parameters
    ----------
    sim : SimModel
    """

    def __init__(self, sim: SimModel):
        mujoco = require_mujoco()
        self._mujoco = mujoco
        self.sim = sim
        model = sim.model
        self.floor = sim.floor_geom
        self.foot_of = np.full(model.ngeom, -1)
        for side, geoms in enumerate(sim.foot_geoms):
            self.foot_of[list(geoms)] = side
        # the feet, the bodies their sole geoms sit on, and the bodies that carry the feet
        carriers = set(sim.foot_bodies) | {int(model.body_parentid[b]) for b in sim.foot_bodies}
        carriers |= {int(model.geom_bodyid[g]) for geoms in sim.foot_geoms for g in geoms}
        self.allowed = np.isin(model.geom_bodyid, sorted(carriers))
        self._f6 = np.zeros(6)
        self.threshold = CONTACT_LOAD * sim.mass * GRAVITY
        self.base = sim.torso_body
        dof = int(model.body_dofadr[self.base])
        self._rate = slice(dof + 3, dof + 6)  # free joint: angular velocity in the body frame
        self._qpos, self._dofs, self._signs = sim.leg_qpos, sim.leg_dofs, sim.leg_signs
        self._feet = sim.foot_bodies
        self._offsets = sim.ankle_offsets
        # a sole's heading: the x axis of its frame, the foot body's rotation times the sole frame
        self._sole_x = [sim.sole_frames[i][:, 0].copy() for i in (0, 1)]

    def feet_yaw(self, data) -> np.ndarray:
        """(2,) the left and right soles' headings, rad."""
        out = np.empty(2)
        for i, (body, x) in enumerate(zip(self._feet, self._sole_x)):
            r = data.xmat[body]
            out[i] = math.atan2(
                r[3] * x[0] + r[4] * x[1] + r[5] * x[2], r[0] * x[0] + r[1] * x[1] + r[2] * x[2]
            )
        return out

    def contacts(self, data) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """Per-foot normal force (2,), per-foot CoP (2, 2), CoP of both (2,), foreign contact."""
        force = np.zeros(2)
        foot_cop = np.full((2, 2), np.nan)
        if data.ncon == 0:
            return force, foot_cop, np.full(2, np.nan), False
        con = data.contact
        geom = con.geom
        first = geom[:, 0] == self.floor
        on_floor = first | (geom[:, 1] == self.floor)
        other = np.where(first, geom[:, 1], geom[:, 0])
        foreign = bool(np.any(on_floor & ~self.allowed[other]))
        foot = np.where(on_floor, self.foot_of[other], -1)
        # A handful of sole contacts: MuJoCo's own decoding of each contact's normal force (any
        # cone) in a short loop costs less than the vectorised bookkeeping would.
        pos = con.pos
        f6 = self._f6
        model = self.sim.model
        mx, my = [0.0, 0.0], [0.0, 0.0]
        fn = [0.0, 0.0]
        for i in np.flatnonzero(foot >= 0).tolist():
            self._mujoco.mj_contactForce(model, data, i, f6)
            side = int(foot[i])
            n = float(f6[0])
            fn[side] += n
            mx[side] += n * float(pos[i, 0])
            my[side] += n * float(pos[i, 1])
        for side in (0, 1):
            force[side] = fn[side]
            if fn[side] > 1e-9:
                foot_cop[side] = mx[side] / fn[side], my[side] / fn[side]
        total = fn[0] + fn[1]
        if total > 1e-9:
            cop = np.array([(mx[0] + mx[1]) / total, (my[0] + my[1]) / total])
        else:
            cop = np.full(2, np.nan)
        return force, foot_cop, cop, foreign

    def ankle_positions(self, data) -> np.ndarray:
        """(2, 3) world positions of the left and right ankle centres, m."""
        out = np.empty((2, 3))
        for i, body in enumerate(self._feet):
            out[i] = data.xpos[body] + data.xmat[body].reshape(3, 3) @ self._offsets[i]
        return out

    def read(self, data, time: float) -> Measurement:
        """The measurement now (``data`` after ``mj_step``/``mj_forward``: positions, contacts).

        Parameters
        ----------
        data : mujoco.MjData
        time : float
            The loop's clock, s.

        Returns
        -------
        Measurement
        """
        self._mujoco.mj_subtreeVel(self.sim.model, data)
        base = self.base
        roll, pitch, yaw = rpy(data.xmat[base])
        force, foot_cop, cop, foreign = self.contacts(data)
        threshold = self.threshold
        return Measurement(
            time=time,
            com=data.subtree_com[base].copy(),
            com_velocity=data.subtree_linvel[base].copy(),
            base_position=data.xpos[base].copy(),
            roll=roll,
            pitch=pitch,
            yaw=yaw,
            base_rate=data.qvel[self._rate].copy(),
            feet=self.ankle_positions(data),
            feet_yaw=self.feet_yaw(data),
            foot_force=force,
            foot_cop=foot_cop,
            cop=cop,
            support=support_code(force[0] >= threshold, force[1] >= threshold),
            foreign_contact=foreign,
            joint_angles=data.qpos[self._qpos] * self._signs,
            joint_velocities=data.qvel[self._dofs] * self._signs,
            joint_torques=data.qfrc_actuator[self._dofs] * self._signs,
        )
