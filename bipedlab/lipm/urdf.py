"""A URDF of a robot's trunk and legs (:meth:`bipedlab.lipm.robots.Robot.to_urdf`), for RViz,
Pinocchio and placo.

Every link frame is the pelvis frame translated to its joint's anchor (the model's zero pose), so
each joint's ``origin`` is the difference of consecutive anchors and its ``axis`` the joint axis;
the foot link carries the sole as a 5 mm box whose bottom face is the sole (turned with the sole
frame when the sole is not level at the zero pose). Masses: the whole mass in the
trunk at the CoM offset, 10 g per leg link (URDF loaders reject massless moving links); the leg
links' real inertias are the model file's business, this file is for kinematics.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

import numpy as np

LINK_MASS = 0.01
"""Mass of each leg link, kg."""

SOLE_THICKNESS = 0.005
"""Thickness of the sole box, m."""


def _v(x) -> str:
    return " ".join(f"{float(c):.9g}" for c in x)


def _inertial(mass: float, com=(0.0, 0.0, 0.0), inertia: float = 1e-5) -> str:
    return (
        f'<inertial><origin xyz="{_v(com)}"/><mass value="{mass:.9g}"/>'
        f'<inertia ixx="{inertia:g}" iyy="{inertia:g}" izz="{inertia:g}" ixy="0" ixz="0" '
        f'iyz="0"/></inertial>'
    )


#: the comment every URDF bipedlab writes starts with (how a rerun knows the file is its own)
GENERATOR = "written by bipedlab (Robot.to_urdf)"


def robot_urdf(robot) -> str:
    """The URDF text of ``robot``'s trunk and legs (see the module docstring).

    Parameters
    ----------
    robot : bipedlab.lipm.robots.Robot
        The robot; its leg chains give the joints, its mass and CoM offset the trunk's inertial.

    Returns
    -------
    str
        A complete URDF document: links in the pelvis frame's orientation (x forward, y left, z up),
        lengths in m, masses in kg, joint limits in rad.
    """
    base = robot.base_body or "pelvis"
    trunk_mass = max(robot.mass - 12 * LINK_MASS, LINK_MASS)
    out = [
        '<?xml version="1.0"?>',
        f"<!-- {GENERATOR} from {robot.source or robot.name} -->",
        f"<robot name={quoteattr(robot.name)}>",
        f"<link name={quoteattr(base)}>{_inertial(trunk_mass, robot.com_offset, 0.01)}</link>",
    ]
    for leg, chain in enumerate(robot.chains):
        anchors = chain.anchor_array
        parent, previous = base, np.zeros(3)
        for i, name in enumerate(chain.joint_names):
            link = f"{name}_link"
            extra = ""
            if i == 5:  # the foot: the sole box, its bottom face the sole
                side = 1.0 if leg == 0 else -1.0
                frame = chain.sole_matrix
                centre = np.asarray(chain.sole) + frame @ np.array(
                    [robot.sole_center[0], side * robot.sole_center[1], SOLE_THICKNESS / 2]
                )
                extra = (
                    f'<collision><origin xyz="{_v(centre - anchors[i])}" rpy="{_v(_rpy(frame))}"/>'
                    f'<geometry><box size="{_v((robot.foot_length, robot.foot_width, SOLE_THICKNESS))}"/>'
                    "</geometry></collision>"
                )
            out.append(f"<link name={quoteattr(link)}>{_inertial(LINK_MASS)}{extra}</link>")
            lo, hi = robot.joint_lower[6 * leg + i], robot.joint_upper[6 * leg + i]
            out.append(
                f'<joint name={quoteattr(name)} type="revolute"><parent link={quoteattr(parent)}/>'
                f'<child link={quoteattr(link)}/><origin xyz="{_v(anchors[i] - previous)}"/>'
                f'<axis xyz="{_v(chain.axes[i])}"/><limit lower="{lo:.9g}" upper="{hi:.9g}" '
                f'effort="{_effort(robot, 6 * leg + i):.9g}" velocity="10"/></joint>'
            )
            parent, previous = link, anchors[i]
    out.append("</robot>")
    return "\n".join(out) + "\n"


def _rpy(rot: np.ndarray) -> tuple[float, float, float]:
    """URDF's fixed-axis roll, pitch, yaw of a rotation matrix (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    pitch = float(np.arcsin(np.clip(-rot[2, 0], -1.0, 1.0)))
    return float(np.arctan2(rot[2, 1], rot[2, 2])), pitch, float(np.arctan2(rot[1, 0], rot[0, 0]))


def _effort(robot, i: int) -> float:
    if robot.servos and np.isfinite(robot.servos[i].torque_limit):
        return float(robot.servos[i].torque_limit)
    return 100.0


__all__ = ["LINK_MASS", "SOLE_THICKNESS", "robot_urdf"]
