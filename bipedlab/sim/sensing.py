"""What a robot's sensors give, read from MuJoCo once per control tick: :class:`Sensors`.

One reader for every loop and every controller (a real robot: IMU, joint encoders, foot
force/torque sensors):

* **base**: the floating base's position, attitude (roll, pitch, yaw: intrinsic z-y-x) and angular
  velocity in its own frame (the IMU's gyro);
* **CoM**: the whole body's centre of mass and its velocity (``subtree_com``/``subtree_linvel``);
* **feet**: the ankle centres (the pattern's foot points) and headings;
* **contact**: per foot the normal force and the centre of pressure of its contacts with the floor,
  and the CoP of both; whether the floor touches anything but the feet and the bodies that carry
  them (a fall). The normal force of a contact is read from the constraint solver's forces
  (``efc_force``; a pyramidal cone's normal is the sum of its edges' forces);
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
from bipedlab.spatial import rpy, yaw_of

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
        carriers = set(sim.foot_bodies) | {int(model.body_parentid[b]) for b in sim.foot_bodies}
        self.allowed = np.isin(model.geom_bodyid, sorted(carriers))
        self.pyramidal = model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
        self.threshold = CONTACT_LOAD * sim.mass * GRAVITY
        self.base = sim.torso_body
        dof = int(model.body_dofadr[self.base])
        self._rate = slice(dof + 3, dof + 6)  # free joint: angular velocity in the body frame
        self._qpos, self._dofs, self._signs = sim.leg_qpos, sim.leg_dofs, sim.leg_signs
        self._feet = sim.foot_bodies
        self._offsets = sim.ankle_offsets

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
        sole = foot >= 0
        if not sole.any():
            return force, foot_cop, np.full(2, np.nan), foreign
        adr = con.efc_address[sole]
        if self.pyramidal:  # the normal force is the sum of the pyramid's edge forces
            rows = np.maximum(2 * (con.dim[sole] - 1), 1)
            starts = np.cumsum(rows) - rows
            idx = np.repeat(adr - starts, rows) + np.arange(rows.sum())
            normal = np.add.reduceat(data.efc_force[idx], starts)
        else:
            normal = data.efc_force[adr]
        pos = con.pos[sole, :2]
        which = foot[sole]
        moment = np.zeros((2, 2))
        for side in (0, 1):
            mine = which == side
            if mine.any():
                force[side] = normal[mine].sum()
                moment[side] = normal[mine] @ pos[mine]
                if force[side] > 1e-9:
                    foot_cop[side] = moment[side] / force[side]
        total = force[0] + force[1]
        cop = (moment[0] + moment[1]) / total if total > 1e-9 else np.full(2, np.nan)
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
            feet_yaw=np.array([yaw_of(data.xmat[b]) for b in self._feet]),
            foot_force=force,
            foot_cop=foot_cop,
            cop=cop,
            support=support_code(force[0] >= threshold, force[1] >= threshold),
            foreign_contact=foreign,
            joint_angles=data.qpos[self._qpos] * self._signs,
            joint_velocities=data.qvel[self._dofs] * self._signs,
            joint_torques=data.qfrc_actuator[self._dofs] * self._signs,
        )
