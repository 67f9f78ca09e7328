"""The built-in MuJoCo model of the AF10, generated from bipedlab's robot description.

The paper gives no masses, so we chose them for a 3.0 kg kid-size robot with ~80 % of the mass in the
upper body, as the paper says: a rigid upper body (trunk, head and arms lumped, arms held) of 2.4 kg and
two 0.3 kg legs. Geometry comes from :class:`bipedlab.lipm.robots.Robot` (``get_robot("af10")``):
hip yaw axes, hip offset, thigh, shank, ankle height, sole size and centre; the joint axes are the
canonical ones (yaw +z, roll +x, pitch +y), so the pattern's angles drive the model unchanged.

Every link is a simple geom (box or capsule) whose mass is given and whose inertia MuJoCo computes
from its shape. The upper body's CoM is placed so that the whole robot's CoM sits at the robot's
``com_offset`` from the pelvis origin when standing at the default CoM height (the LIPM's point mass).

Contacts: only the soles touch the floor in normal walking; the other links collide with the floor
too (so a fall is a contact), but no link collides with another (the planner keeps the feet apart).

Servos: MuJoCo position actuators, ``kp`` :data:`SERVO_KP`, damping ``kv`` :data:`SERVO_KV`, torque
limit :data:`SERVO_TORQUE` (a Dynamixel MX-106-class servo, 8.4 N m stall), with rotor inertia
:data:`SERVO_ARMATURE` and joint damping :data:`JOINT_DAMPING`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bipedlab.lipm.kinematics import LEFT, RIGHT, solve_leg_ik

TORSO = "torso"
"""Name of the floating-base body."""

FEET = ("l_ankle_roll_link", "r_ankle_roll_link")
"""Names of the left and right foot bodies (their origin: the ankle axes' crossing)."""

TOTAL_MASS = 3.0
"""kg."""

UPPER_BODY_FRACTION = 0.8
"""Share of the mass above the hips (the paper: ~80 %)."""

SERVO_KP = 60.0
"""Position gain of every leg servo, N m/rad."""

SERVO_KV = 0.5
"""Velocity gain (damping) of every leg servo, N m s/rad."""

SERVO_TORQUE = 8.4
"""Torque limit of every servo, N m."""

SERVO_ARMATURE = 0.005
"""Reflected rotor inertia of every joint, kg m^2."""

JOINT_DAMPING = 0.05
"""Passive viscous friction of every joint, N m s/rad."""

TIMESTEP = 0.002
"""Physics time step, s."""

FRICTION = 1.0
"""Sole-floor sliding friction coefficient."""

SOLE_THICKNESS = 0.01
"""Thickness of the sole box, m."""


@dataclass(frozen=True)
class LegMasses:
    """Masses of one leg's links, kg (they sum to (1 - UPPER_BODY_FRACTION) TOTAL_MASS / 2).

    Attributes
    ----------
    hip, thigh, shank, ankle, foot : float
        Mass of each link, kg: the hip yaw/roll servos, the thigh with its pitch servo, the shank
        with the knee servo, the ankle bracket, the sole plate.
    """

    hip: float = 0.04  # yaw and roll servos around the hip joint
    thigh: float = 0.10  # pitch servo and thigh frame
    shank: float = 0.09  # knee servo and shank frame
    ankle: float = 0.02  # ankle pitch/roll servos' bracket
    foot: float = 0.05  # sole plate

    @property
    def total(self) -> float:
        """Mass of the whole leg, kg."""
        return self.hip + self.thigh + self.shank + self.ankle + self.foot


LEG_MASSES = LegMasses()

_SIDES = ((LEFT, "l"), (RIGHT, "r"))


def _fmt(v) -> str:
    return " ".join(f"{float(x):.6g}" for x in np.atleast_1d(v))


def _leg_xml(robot, side: int, prefix: str, names: tuple[str, ...]) -> str:
    mirror = np.array([1.0, side, 1.0])
    yaw_origin = np.asarray(robot.hip_yaw_origin) * mirror
    offset = np.asarray(robot.hip_offset) * mirror
    sole = np.array(
        [
            robot.sole_center[0],
            side * robot.sole_center[1],
            -robot.ankle_height + SOLE_THICKNESS / 2,
        ]
    )
    sole_size = (robot.foot_length / 2, robot.foot_width / 2, SOLE_THICKNESS / 2)
    lo = robot.joint_lower[:6] if side == LEFT else robot.joint_lower[6:]
    hi = robot.joint_upper[:6] if side == LEFT else robot.joint_upper[6:]
    axes = robot.joint_axes[:6] if side == LEFT else robot.joint_axes[6:]

    def joint(i: int) -> str:
        return f'<joint name="{names[i]}" axis="{_fmt(axes[i])}" range="{lo[i]:.6g} {hi[i]:.6g}"/>'

    m = LEG_MASSES
    t, s = robot.thigh, robot.shank
    return f"""
      <body name="{prefix}_hip_yaw_link" pos="{_fmt(yaw_origin)}">
        {joint(0)}
        <geom class="link" type="box" size="0.012 0.012 0.006" pos="{_fmt(offset / 2)}" mass="{m.hip / 2:.6g}"/>
        <body name="{prefix}_hip_roll_link" pos="{_fmt(offset)}">
          {joint(1)}
          <geom class="link" type="box" size="0.015 0.015 0.012" mass="{m.hip / 2:.6g}"/>
          <body name="{prefix}_hip_pitch_link">
            {joint(2)}
            <geom class="link" type="capsule" size="0.018" fromto="0 0 -0.015 0 0 {-t + 0.015:.6g}" mass="{m.thigh:.6g}"/>
            <body name="{prefix}_knee_link" pos="0 0 {-t:.6g}">
              {joint(3)}
              <geom class="link" type="capsule" size="0.016" fromto="0 0 -0.015 0 0 {-s + 0.015:.6g}" mass="{m.shank:.6g}"/>
              <body name="{prefix}_ankle_pitch_link" pos="0 0 {-s:.6g}">
                {joint(4)}
                <geom class="link" type="box" size="0.012 0.012 0.012" mass="{m.ankle:.6g}"/>
                <body name="{prefix}_ankle_roll_link">
                  {joint(5)}
                  <geom name="{prefix}_sole" class="sole" type="box" size="{_fmt(sole_size)}" pos="{_fmt(sole)}" mass="{m.foot:.6g}"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>"""


def _mjcf(robot, torso_com: np.ndarray, standing_height: float) -> str:
    upper = UPPER_BODY_FRACTION * TOTAL_MASS
    names = tuple(robot.joint_names)
    legs = "".join(
        _leg_xml(robot, side, prefix, names[:6] if side == LEFT else names[6:])
        for side, prefix in _SIDES
    )
    actuators = "\n    ".join(f'<position name="{n}_servo" joint="{n}"/>' for n in names)
    return f"""<mujoco model="af10 (bipedlab)">
  <compiler angle="radian" autolimits="true" inertiafromgeom="true"/>
  <option timestep="{TIMESTEP}"/>
  <statistic center="0 0 0.25" extent="0.8"/>
  <visual><global azimuth="150" elevation="-15"/></visual>
  <default>
    <joint damping="{JOINT_DAMPING}" armature="{SERVO_ARMATURE}"/>
    <position kp="{SERVO_KP}" kv="{SERVO_KV}" forcerange="{-SERVO_TORQUE} {SERVO_TORQUE}" ctrlrange="-3.14159 3.14159"/>
    <default class="link"><geom contype="2" conaffinity="0" rgba="0.75 0.75 0.8 1"/></default>
    <default class="sole"><geom contype="1" conaffinity="0" friction="{FRICTION} 0.005 0.0001" rgba="0.2 0.2 0.25 1"/></default>
  </default>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="256" height="1536"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="300" height="300" mark="edge" markrgb="0.8 0.8 0.8"/>
    <material name="grid" texture="grid" texrepeat="8 8" texuniform="true" reflectance="0.2"/>
  </asset>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="1" conaffinity="3" friction="{FRICTION} 0.005 0.0001"/>
    <body name="{TORSO}" pos="0 0 {standing_height:.6g}">
      <freejoint/>
      <camera name="track" mode="trackcom" pos="0.4 -1.2 0.3" xyaxes="0.95 0.31 0 -0.06 0.2 0.98"/>
      <geom class="link" type="box" size="0.05 0.07 0.1" pos="{_fmt(torso_com)}" mass="{upper:.6g}" rgba="0.3 0.45 0.7 1"/>{legs}
    </body>
  </worldbody>
  <actuator>
    {actuators}
  </actuator>
</mujoco>
"""


def generate(robot) -> str:
    """MJCF text of the AF10 for ``robot``.

    The upper body's CoM is solved so that, standing with level soles under the hips at the robot's
    default CoM height, the whole-body CoM is at ``robot.com_offset`` in the pelvis frame.

    Parameters
    ----------
    robot : Robot
        ``get_robot("af10")`` or a variant of it (its leg geometry, mass and gait).

    Returns
    -------
    str
        A complete MJCF scene (floor, free-floating pelvis, 12 position-servo leg joints).
    """
    from bipedlab.lipm.robot_model import require_mujoco

    mujoco = require_mujoco("the AF10 model")
    # Standing pose: soles under the hip yaw axes, pelvis at the CoM height minus the CoM offset.
    pelvis_height = robot.gait.com_height - robot.com_offset[2]
    joints = []
    for side, _ in _SIDES:
        foot = np.array([0.0, side * robot.hip_yaw_origin[1], -pelvis_height])
        joints.append(solve_leg_ik(robot, side, foot, check_limits=False))
    q = np.concatenate(joints)
    upper = UPPER_BODY_FRACTION * TOTAL_MASS
    torso_com = np.zeros(3)
    for _ in range(2):  # linear in torso_com: the second pass is exact
        model = mujoco.MjModel.from_xml_string(_mjcf(robot, torso_com, pelvis_height))
        data = mujoco.MjData(model)
        for i, name in enumerate(robot.joint_names):
            data.joint(name).qpos[0] = q[i]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        com = data.subtree_com[model.body(TORSO).id] - data.xpos[model.body(TORSO).id]
        torso_com = torso_com + (np.asarray(robot.com_offset) - com) * TOTAL_MASS / upper
    return _mjcf(robot, torso_com, pelvis_height)
