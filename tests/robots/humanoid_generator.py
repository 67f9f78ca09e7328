"""Procedural humanoids for the tests: MJCF text built from parameters, with what was built.

The tests cannot use the public humanoid models (they are not part of the project), so this module
writes humanoids that cover their makers' conventions: hips yaw-roll-pitch or pitch-roll-yaw, hip
axes tilted 0-45 deg, ankle roll before pitch, axes pointing either way, a knee off the hip-ankle
line, contacts by collision bitmask or by explicit ``<pair>`` elements with every geom
``contype="0" conaffinity="0"``, position servos (strong or too weak) or torque motors behind a gear,
a standing keyframe or none (or one that does not stand), feet of a box, two capsules, two
cylinders, four spheres or a mesh given by its vertices, on a welded sole body and pitched at the
zero pose, masses 3-90 kg. :class:`Humanoid` holds the parameters and what a reader must find
(hip width, thigh, shank, ankle height, sole rectangle, mass, roles), computed here from the
construction, independently of bipedlab's reader.

Geometry (left leg; the right leg is its mirror image, y -> -y, each axis mirrored as a rotation
axis is, then turned by ``right_flip``): the hip centre at (0, w/2, -hip_drop) below the pelvis
origin, where all three hip axes cross (the first one's joint anchor sits ``first_axis_offset``
along its own axis); the knee axis ``knee_forward`` ahead of it and ``thigh_drop`` below; the ankle
axes crossing directly below the hip centre, ``shank_drop`` below the knee; the sole plane
``ankle_height`` below the ankle centre, pitched by ``sole_tilt_deg`` about the point below it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

G = 9.81

ROLE_AXES = {"yaw": "z", "roll": "x", "pitch": "y"}
HIP_ORDERS = {"yrp": ("yaw", "roll", "pitch"), "pry": ("pitch", "roll", "yaw")}
CANONICAL_RANGE = {  # about the role's +x/+y/+z axis, rad
    "hip_yaw": (-0.8, 0.8),
    "hip_roll": (-0.5, 0.5),
    "hip_pitch": (-2.0, 1.0),
    "knee": (0.0, 2.4),
    "ankle_pitch": (-1.0, 1.0),
    "ankle_roll": (-0.5, 0.5),
}
LINK_SHARE = {  # share of the total mass of each leg body; the trunk holds the rest
    "hip1": 0.01,
    "hip2": 0.01,
    "thigh": 0.10,
    "shank": 0.06,
    "ankle1": 0.005,
    "foot": 0.04,
}
ARM_SHARE = 0.03  # each arm


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _ry(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _v(x) -> str:
    return " ".join(f"{float(c):.10g}" for c in x)


@dataclass(frozen=True)
class Humanoid:
    """A generated humanoid's parameters (lengths in m, angles in degrees, masses in kg).

    Attributes
    ----------
    name : str
    mass : float
        Total mass.
    leg : float
        Leg scale: the hip-to-ankle drop ``thigh_drop + shank_drop``.
    hip_order : str
        ``"yrp"`` (yaw, roll, pitch from the pelvis) or ``"pry"``.
    hip_tilt_deg : float
        Tilt of the hip's yaw and roll axes about y (both, keeping them perpendicular).
    ankle_order : str
        ``"pr"`` (pitch then roll) or ``"rp"``.
    signs : tuple[int, ...]
        Six +1/-1: direction of each left-leg joint's axis relative to its role's axis (the
        roles in chain order).
    right_flip : tuple[int, ...]
        Six +1/-1 applied to the right leg's mirrored axes.
    contacts : str
        ``"bitmask"`` or ``"pair"`` (every geom contype 0, explicit pairs foot-floor).
    actuators : str
        ``"position"`` (strong servos), ``"weak"`` (kp 1), ``"motor"`` (torque motors, ``gear``).
    gear : float
        The motors' gear.
    keyframe : str
        ``"stand"`` (a keyframe named "stand" that stands), ``"bad"`` (one foot lifted), ``"none"``.
    foot : str
        ``"box"``, ``"capsules"``, ``"cylinders"``, ``"spheres"``, ``"mesh"``.
    welded_sole : bool
        The foot's geoms on a child body without a joint.
    sole_tilt_deg : float
        Pitch of the sole at the zero pose (needs ``welded_sole``).
    knee_forward : float
        The knee axis ahead of the hip-ankle line at the zero pose, share of ``leg``.
    first_axis_offset : float
        The first hip joint's anchor along its own axis from the hip centre, share of ``leg``.
    floor : bool
        Include a floor plane (a scene), else a bare robot.
    foot_yaw_deg : float
        The foot body's frame turned about z from the pelvis's at the zero pose (its contents
        turned back: the same foot, described in other axes; the Berkeley Humanoid's turn 90).
    """

    name: str = "gen"
    mass: float = 30.0
    leg: float = 0.6
    hip_order: str = "yrp"
    hip_tilt_deg: float = 0.0
    ankle_order: str = "pr"
    signs: tuple = (1, 1, 1, 1, 1, 1)
    right_flip: tuple = (1, 1, 1, 1, 1, 1)
    contacts: str = "bitmask"
    actuators: str = "position"
    gear: float = 1.0
    keyframe: str = "stand"
    foot: str = "box"
    welded_sole: bool = False
    sole_tilt_deg: float = 0.0
    knee_forward: float = 0.0
    first_axis_offset: float = 0.0
    floor: bool = True
    foot_yaw_deg: float = 0.0

    # -- what a reader must find ------------------------------------------------------------
    @property
    def hip_width(self) -> float:
        return 0.35 * self.leg

    @property
    def hip_drop(self) -> float:
        return 0.08 * self.leg

    @property
    def thigh_drop(self) -> float:
        return 0.52 * self.leg

    @property
    def shank_drop(self) -> float:
        return 0.48 * self.leg

    @property
    def thigh(self) -> float:
        return math.hypot(self.knee_forward * self.leg, self.thigh_drop)

    @property
    def shank(self) -> float:
        return math.hypot(self.knee_forward * self.leg, self.shank_drop)

    @property
    def ankle_drop(self) -> float:
        return 0.09 * self.leg

    @property
    def ankle_height(self) -> float:
        """From the ankle centre to the sole plane along its normal."""
        return self.ankle_drop * math.cos(math.radians(self.sole_tilt_deg))

    @property
    def foot_length(self) -> float:
        return 0.42 * self.leg

    @property
    def foot_width(self) -> float:
        return 0.16 * self.leg

    @property
    def foot_centre(self) -> tuple[float, float]:
        """The foot geometry's centre from the point below the ankle (left foot), m."""
        return 0.12 * self.leg, 0.02 * self.leg

    @property
    def rounding(self) -> float:
        """Radius of the capsules, cylinders and spheres of the foot, m."""
        return 0.02 * self.leg

    @property
    def expected_sole(self) -> tuple[float, float, float, float]:
        """(length, width, centre x, centre y) of the sole rectangle the contact points span,
        the centre from the sole point (the ankle centre's projection on the sole plane)."""
        length, width, r = self.foot_length, self.foot_width, self.rounding
        cx, cy = self.foot_centre
        cx += self.ankle_drop * math.sin(math.radians(self.sole_tilt_deg))
        if self.foot == "capsules" or self.foot == "spheres":
            return length - 2 * r, width - 2 * r, cx, cy
        if self.foot == "cylinders":
            return length - 2 * r, width, cx, cy
        return length, width, cx, cy

    @property
    def roles(self) -> tuple[str, ...]:
        hip = tuple(f"hip_{r}" for r in HIP_ORDERS[self.hip_order])
        ankle = (
            ("ankle_pitch", "ankle_roll")
            if self.ankle_order == "pr"
            else (
                "ankle_roll",
                "ankle_pitch",
            )
        )
        return hip + ("knee",) + ankle

    @property
    def closed_form(self) -> bool:
        """Whether the leg is the closed-form IK's exactly."""
        return (
            self.roles == ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
            and self.hip_tilt_deg == 0
            and self.knee_forward == 0
            and self.sole_tilt_deg == 0
        )

    @property
    def torque_limit(self) -> float:
        return 3.0 * self.mass * G * self.leg

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(f"{side}_{r}" for side in ("l", "r") for r in self.roles)

    # -- construction -------------------------------------------------------------------------
    def role_axis(self, role: str) -> np.ndarray:
        """The role's axis for the left leg before its sign (tilted for hip yaw and roll)."""
        tilt = _ry(math.radians(self.hip_tilt_deg))
        base = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}
        kind = role.split("_")[-1] if role != "knee" else "pitch"
        axis = base[ROLE_AXES[kind]]
        if role in ("hip_yaw", "hip_roll"):
            axis = tilt @ axis
        return axis

    def axes(self, side: int) -> list[np.ndarray]:
        """The six joint axes of a leg (side +1 left, -1 right), pelvis frame, zero pose."""
        out = []
        for i, role in enumerate(self.roles):
            a = self.signs[i] * self.role_axis(role)
            if side < 0:  # a rotation axis mirrored in y: (x, y, z) -> (-x, y, -z)
                a = self.right_flip[i] * np.array([-a[0], a[1], -a[2]])
            out.append(a)
        return out

    def ranges(self, side: int) -> list[tuple[float, float]]:
        """Joint ranges: the role's canonical range, flipped with the axis (a mirrored axis turns
        the mirrored motion by the same angle, so the right leg flips only with ``right_flip``)."""
        out = []
        for i, role in enumerate(self.roles):
            lo, hi = CANONICAL_RANGE[role]
            flip = self.signs[i] * (self.right_flip[i] if side < 0 else 1)
            out.append((lo, hi) if flip > 0 else (-hi, -lo))
        return out

    def link_masses(self) -> dict[str, float]:
        legs = {k: v * self.mass for k, v in LINK_SHARE.items()}
        trunk = self.mass * (1.0 - 2 * sum(LINK_SHARE.values()) - 2 * ARM_SHARE)
        return {"trunk": trunk, "arm": ARM_SHARE * self.mass, **legs}

    @property
    def armature(self) -> float:
        return max(0.002, 0.0005 * self.mass)

    @property
    def standing_height(self) -> float:
        """Pelvis origin above the sole plane at the zero pose."""
        return self.hip_drop + self.thigh_drop + self.shank_drop + self.ankle_drop


def _inertial(
    mass: float, half: tuple[float, float, float], pos=(0.0, 0.0, 0.0), turn: str = ""
) -> str:
    a, b, c = (2 * h for h in half)
    diag = (mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12)
    return f'<inertial pos="{_v(pos)}"{turn} mass="{mass:.10g}" diaginertia="{_v(diag)}"/>'


def _foot_geoms(h: Humanoid, side: int, cls: str) -> str:
    """The foot's contact geoms, their sole plane at z = 0 of the frame they are written in."""
    length, width, r = h.foot_length, h.foot_width, h.rounding
    cx, cy = h.foot_centre
    cy *= side
    t = 0.02 * h.leg
    name = f"{'l' if side > 0 else 'r'}_sole"
    if h.foot == "box":
        size = _v((length / 2, width / 2, t / 2))
        return f'<geom name="{name}" class="{cls}" type="box" size="{size}" pos="{_v((cx, cy, t / 2))}"/>'
    if h.foot == "capsules":
        half = length / 2 - r
        return "".join(
            f'<geom name="{name}{k}" class="{cls}" type="capsule" size="{r:.10g} {half:.10g}" '
            f'pos="{_v((cx, cy + dy, r))}" euler="0 {math.pi / 2:.10g} 0"/>'
            for k, dy in enumerate((width / 2 - r, -(width / 2 - r)))
        )
    if h.foot == "cylinders":
        return "".join(
            f'<geom name="{name}{k}" class="{cls}" type="cylinder" size="{r:.10g} {width / 2:.10g}" '
            f'pos="{_v((cx + dx, cy, r))}" euler="{math.pi / 2:.10g} 0 0"/>'
            for k, dx in enumerate((length / 2 - r, -(length / 2 - r)))
        )
    if h.foot == "spheres":
        return "".join(
            f'<geom name="{name}{k}" class="{cls}" type="sphere" size="{r:.10g}" '
            f'pos="{_v((cx + dx, cy + dy, r))}"/>'
            for k, (dx, dy) in enumerate(
                (sx * (length / 2 - r), sy * (width / 2 - r)) for sx in (1, -1) for sy in (1, -1)
            )
        )
    if h.foot == "mesh":
        return f'<geom name="{name}" class="{cls}" type="mesh" mesh="{name}_mesh" pos="{_v((cx, cy, 0))}"/>'
    raise ValueError(h.foot)


def _foot_mesh(h: Humanoid, side: int) -> str:
    """A frustum: the sole rectangle at z = 0, a smaller top 0.03 leg above."""
    length, width, t = h.foot_length, h.foot_width, 0.03 * h.leg
    bottom = [(sx * length / 2, sy * width / 2, 0.0) for sx in (1, -1) for sy in (1, -1)]
    top = [(0.8 * x, 0.7 * y, t) for x, y, _ in bottom]
    name = f"{'l' if side > 0 else 'r'}_sole_mesh"
    return f'<mesh name="{name}" vertex="{_v(np.ravel(bottom + top))}"/>'


def mjcf(h: Humanoid) -> str:
    """The MJCF text of ``h`` (a scene with a floor unless ``h.floor`` is false)."""
    m = h.link_masses()
    leg = h.leg
    contact_bits = (
        'contype="0" conaffinity="0"' if h.contacts == "pair" else 'contype="1" conaffinity="1"'
    )
    body_bits = 'contype="0" conaffinity="0"'
    limit = h.torque_limit
    lines = [f'<mujoco model="{h.name}">', '<compiler angle="radian" autolimits="true"/>']
    lines.append('<option timestep="0.002" integrator="implicitfast"/>')
    lines.append(
        "<default>"
        f'<joint armature="{h.armature:.10g}" damping="{0.01 * h.mass:.10g}"/>'
        f'<default class="visual"><geom {body_bits} group="1" mass="0"/></default>'
        f'<default class="contact"><geom {contact_bits} mass="0" friction="1 0.005 0.0001"/></default>'
        "</default>"
    )
    if h.foot == "mesh":
        lines.append("<asset>" + _foot_mesh(h, 1) + _foot_mesh(h, -1) + "</asset>")
    lines.append("<worldbody>")
    if h.floor:
        lines.append('<geom name="floor" type="plane" size="0 0 0.05"/>')
        lines.append('<light pos="0 0 3" dir="0 0 -1"/>')
    z0 = h.standing_height
    trunk_half = (0.12 * leg, h.hip_width / 2 + 0.04 * leg, 0.3 * leg)
    lines.append(f'<body name="pelvis" pos="0 0 {z0:.10g}"><freejoint name="root"/>')
    lines.append(_inertial(m["trunk"], trunk_half, (0.0, 0.0, 0.25 * leg)))
    lines.append(
        f'<geom name="trunk" type="box" {contact_bits} size="{_v(trunk_half)}" '
        f'pos="{_v((0, 0, 0.25 * leg))}"/>'
    )
    for side in (1, -1):
        s = "l" if side > 0 else "r"
        axes, ranges = h.axes(side), h.ranges(side)
        names = [f"{s}_{r}" for r in h.roles]
        hip = np.array([0.0, side * h.hip_width / 2, -h.hip_drop])
        first_anchor = h.first_axis_offset * leg * axes[0]
        link = 0.03 * leg
        # hip bodies at the hip centre, frames aligned with the pelvis
        bodies = [
            (f"{s}_hip1", hip, m["hip1"], first_anchor),
            (f"{s}_hip2", np.zeros(3), m["hip2"], np.zeros(3)),
            (f"{s}_thigh", np.zeros(3), m["thigh"], np.zeros(3)),
            (
                f"{s}_shank",
                np.array([h.knee_forward * leg, 0.0, -h.thigh_drop]),
                m["shank"],
                np.zeros(3),
            ),
            (
                f"{s}_ankle1",
                np.array([-h.knee_forward * leg, 0.0, -h.shank_drop]),
                m["ankle1"],
                np.zeros(3),
            ),
            (f"{s}_foot", np.zeros(3), m["foot"], np.zeros(3)),
        ]
        for i, (bname, pos, mass, anchor) in enumerate(bodies):
            lo, hi = ranges[i]
            if bname.endswith("thigh"):
                inertial = _inertial(
                    mass, (link, link, h.thigh_drop / 2), (0, 0, -h.thigh_drop / 2)
                )
                end = _v((h.knee_forward * leg, 0, -h.thigh_drop))
                visual = (
                    f'<geom class="visual" type="capsule" fromto="0 0 0 {end}" size="{link:.10g}"/>'
                )
            elif bname.endswith("shank"):
                inertial = _inertial(
                    mass, (link, link, h.shank_drop / 2), (0, 0, -h.shank_drop / 2)
                )
                end = _v((-h.knee_forward * leg, 0, -h.shank_drop))
                visual = (
                    f'<geom class="visual" type="capsule" fromto="0 0 0 {end}" size="{link:.10g}"/>'
                )
            elif bname.endswith("foot"):
                inertial = _inertial(
                    mass,
                    (h.foot_length / 2, h.foot_width / 2, h.ankle_drop / 2),
                    (h.foot_centre[0], side * h.foot_centre[1], -h.ankle_drop / 2),
                )
                visual = ""
            else:
                inertial = _inertial(mass, (link, link, link))
                visual = f'<geom class="visual" type="sphere" size="{link:.10g}"/>'
            axis = np.asarray(axes[i], dtype=float)
            frame = ""
            if bname.endswith("foot") and h.foot_yaw_deg:
                # the body turned by the yaw; what it holds described in its turned axes
                turn = math.radians(h.foot_yaw_deg)
                c, sn = math.cos(turn), math.sin(turn)
                back = np.array([[c, sn, 0.0], [-sn, c, 0.0], [0.0, 0.0, 1.0]])
                axis, anchor = back @ axis, back @ np.asarray(anchor, dtype=float)
                frame = f' euler="0 0 {turn:.10g}"'
                centre = (h.foot_centre[0], side * h.foot_centre[1], -h.ankle_drop / 2)
                inertial = _inertial(
                    mass,
                    (h.foot_length / 2, h.foot_width / 2, h.ankle_drop / 2),
                    back @ np.array(centre),
                    f' euler="0 0 {-turn:.10g}"',
                )
            lines.append(f'<body name="{bname}" pos="{_v(pos)}"{frame}>')
            lines.append(inertial)
            lines.append(
                f'<joint name="{names[i]}" pos="{_v(anchor)}" axis="{_v(axis)}" '
                f'range="{lo:.10g} {hi:.10g}"/>'
            )
            if visual:
                lines.append(visual)
        sole_pos = (0.0, 0.0, -h.ankle_drop)
        if h.foot_yaw_deg:  # back to the pelvis's axes for the sole
            lines.append(f'<frame euler="0 0 {-math.radians(h.foot_yaw_deg):.10g}">')
        if h.welded_sole or h.sole_tilt_deg:
            lines.append(
                f'<body name="{s}_sole_plate" pos="{_v(sole_pos)}" '
                f'euler="0 {math.radians(h.sole_tilt_deg):.10g} 0">'
                + _foot_geoms(h, side, "contact")
                + "</body>"
            )
        else:
            geoms = _foot_geoms(h, side, "contact")
            lines.append(f'<frame pos="{_v(sole_pos)}">{geoms}</frame>')
        if h.foot_yaw_deg:
            lines.append("</frame>")
        lines.append("</body>" * len(bodies))
    for side in (1, -1):  # an arm each side: a shoulder pitch hinge
        s = "l" if side > 0 else "r"
        lines.append(
            f'<body name="{s}_arm" pos="{_v((0, side * (h.hip_width / 2 + 0.06 * leg), 0.5 * leg))}">'
            + _inertial(m["arm"], (0.03 * leg, 0.03 * leg, 0.2 * leg), (0, 0, -0.2 * leg))
            + f'<joint name="{s}_shoulder" axis="0 1 0" range="-2 2"/>'
            + f'<geom class="visual" type="capsule" fromto="0 0 0 0 0 {-0.4 * leg:.10g}" '
            + f'size="{0.03 * leg:.10g}"/>'
            + "</body>"
        )
    lines.append("</body></worldbody>")
    if h.contacts == "pair" and h.floor:
        lines.append("<contact>")
        for side in ("l", "r"):
            for gname in _foot_geom_names(h, side):
                lines.append(
                    f'<pair geom1="floor" geom2="{gname}" friction="1 1 0.005 0.0001 0.0001"/>'
                )
        lines.append("</contact>")
    joints = list(h.joint_names) + ["l_shoulder", "r_shoulder"]
    lines.append("<actuator>")
    kp = 5.0 * h.mass * G * leg
    for name in joints:
        if h.actuators == "motor":
            c = limit / h.gear
            lines.append(
                f'<motor name="{name}_act" joint="{name}" gear="{h.gear:.10g}" '
                f'ctrlrange="{-c:.10g} {c:.10g}"/>'
            )
        else:
            gain = kp if h.actuators == "position" else 1.0
            lines.append(
                f'<position name="{name}_act" joint="{name}" kp="{gain:.10g}" kv="{0.02 * gain:.10g}" '
                f'forcerange="{-limit:.10g} {limit:.10g}"/>'
            )
    lines.append("</actuator>")
    if h.keyframe != "none":
        lines.append(_keyframe(h))
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"


def _foot_geom_names(h: Humanoid, side: str) -> list[str]:
    n = {"box": 1, "mesh": 1, "capsules": 2, "cylinders": 2, "spheres": 4}[h.foot]
    return [f"{side}_sole"] if n == 1 else [f"{side}_sole{k}" for k in range(n)]


def _keyframe(h: Humanoid) -> str:
    """Straight legs with level soles ("stand"), or one foot lifted by its hip ("bad")."""
    qpos = [0.0, 0.0, h.standing_height, 1.0, 0.0, 0.0, 0.0]
    for side in (1, -1):
        angles = [0.0] * 6
        pitch = h.roles.index("ankle_pitch")
        a = h.axes(side)[pitch]
        if h.sole_tilt_deg:  # turn the foot back level about its pitch axis
            angles[pitch] = -math.radians(h.sole_tilt_deg) / float(a[1])
        if h.keyframe == "bad" and side > 0:
            hp = h.roles.index("hip_pitch")
            angles[hp] = -0.5 / float(h.axes(side)[hp][1])
        qpos += angles
    qpos += [0.0, 0.0]  # the arms
    return f'<keyframe><key name="stand" qpos="{_v(qpos)}"/></keyframe>'


# ---------------------------------------------------------------------------------------------
# A URDF of a compiled tree model (hinge joints), for the URDF tests.


def _rpy(rot: np.ndarray) -> tuple[float, float, float]:
    pitch = math.asin(max(-1.0, min(1.0, -rot[2, 0])))
    return math.atan2(rot[2, 1], rot[2, 2]), pitch, math.atan2(rot[1, 0], rot[0, 0])


def _quat_mat(q) -> np.ndarray:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def urdf_of(model, torque_limit: float) -> str:
    """A URDF of a compiled MuJoCo tree with a free base and hinge joints (no floor, no actuators).

    Each body becomes a link whose frame sits at its joint's anchor; its inertial, its box, sphere,
    capsule and cylinder geoms (meshes as their bounding boxes) with their collision flags dropped
    (URDF collides everything), each hinge a revolute joint with its range and ``torque_limit``.
    """
    import mujoco

    def name(kind, i):
        return mujoco.mj_id2name(model, kind, i)

    shift = np.zeros((model.nbody, 3))  # the link frame's origin in the body frame
    for b in range(1, model.nbody):
        j = model.body_jntadr[b]
        if model.body_jntnum[b] and model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            shift[b] = model.jnt_pos[j]
    out = ['<?xml version="1.0"?>', f'<robot name="{name(mujoco.mjtObj.mjOBJ_BODY, 1)}_urdf">']
    for b in range(1, model.nbody):
        rot_i = _quat_mat(model.body_iquat[b])
        inertia = rot_i @ np.diag(model.body_inertia[b]) @ rot_i.T
        ipos = model.body_ipos[b] - shift[b]
        parts = [
            f'<inertial><origin xyz="{_v(ipos)}"/><mass value="{model.body_mass[b]:.10g}"/>'
            f'<inertia ixx="{inertia[0, 0]:.10g}" ixy="{inertia[0, 1]:.10g}" ixz="{inertia[0, 2]:.10g}" '
            f'iyy="{inertia[1, 1]:.10g}" iyz="{inertia[1, 2]:.10g}" izz="{inertia[2, 2]:.10g}"/></inertial>'
        ]
        for g in range(model.ngeom):
            if model.geom_bodyid[g] != b or model.geom_group[g] == 1:  # not visual geoms
                continue
            kind = model.geom_type[g]
            size = model.geom_size[g]
            pos = model.geom_pos[g] - shift[b]
            rot = _quat_mat(model.geom_quat[g])
            if kind == mujoco.mjtGeom.mjGEOM_BOX:
                shape = f'<box size="{_v(2 * size)}"/>'
            elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
                shape = f'<sphere radius="{size[0]:.10g}"/>'
            elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
                shape = f'<capsule radius="{size[0]:.10g}" length="{2 * size[1]:.10g}"/>'
            elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
                shape = f'<cylinder radius="{size[0]:.10g}" length="{2 * size[1]:.10g}"/>'
            elif kind == mujoco.mjtGeom.mjGEOM_MESH:
                pos = pos + rot @ model.geom_aabb[g, :3]
                shape = f'<box size="{_v(2 * model.geom_aabb[g, 3:])}"/>'
            else:
                continue
            parts.append(
                f'<collision><origin xyz="{_v(pos)}" rpy="{_v(_rpy(rot))}"/>'
                f"<geometry>{shape}</geometry></collision>"
            )
        out.append(f'<link name="{name(mujoco.mjtObj.mjOBJ_BODY, b)}">{"".join(parts)}</link>')
        parent = int(model.body_parentid[b])
        if parent == 0:
            continue
        rot = _quat_mat(model.body_quat[b])
        origin = model.body_pos[b] + rot @ shift[b] - shift[parent]
        j = model.body_jntadr[b]
        pname, cname = name(mujoco.mjtObj.mjOBJ_BODY, parent), name(mujoco.mjtObj.mjOBJ_BODY, b)
        head = (
            f'<origin xyz="{_v(origin)}" rpy="{_v(_rpy(rot))}"/><parent link="{pname}"/>'
            f'<child link="{cname}"/>'
        )
        if model.body_jntnum[b] and model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            lo, hi = model.jnt_range[j]
            out.append(
                f'<joint name="{name(mujoco.mjtObj.mjOBJ_JOINT, j)}" type="revolute">{head}'
                f'<axis xyz="{_v(model.jnt_axis[j])}"/><limit lower="{lo:.10g}" upper="{hi:.10g}" '
                f'effort="{torque_limit:.10g}" velocity="20"/></joint>'
            )
        else:
            out.append(f'<joint name="{cname}_fixed" type="fixed">{head}</joint>')
    out.append("</robot>")
    return "\n".join(out) + "\n"


def variety() -> list[Humanoid]:
    """The test set: every convention above at least once, masses 3-90 kg."""
    return [
        Humanoid("kid_box", mass=3.0, leg=0.22),
        Humanoid(
            "tilted45_pairs",
            mass=16.0,
            leg=0.40,
            hip_tilt_deg=45.0,
            contacts="pair",
            actuators="weak",
            foot="capsules",
            signs=(1, -1, 1, 1, -1, 1),
            foot_yaw_deg=90.0,
        ),
        Humanoid(
            "pry_motor_rp",
            mass=40.0,
            leg=0.57,
            hip_order="pry",
            hip_tilt_deg=15.0,
            ankle_order="rp",
            actuators="motor",
            gear=10.0,
            keyframe="none",
            foot="mesh",
            right_flip=(1, -1, 1, -1, 1, -1),
        ),
        Humanoid(
            "apollo_like",
            mass=81.0,
            leg=0.85,
            hip_tilt_deg=35.0,
            contacts="pair",
            foot="box",
            knee_forward=-0.06,
            keyframe="bad",
            signs=(-1, 1, -1, -1, 1, -1),
        ),
        Humanoid(
            "cylinders_tilted_sole",
            mass=16.0,
            leg=0.40,
            foot="cylinders",
            welded_sole=True,
            sole_tilt_deg=10.0,
            actuators="weak",
        ),
        Humanoid(
            "spheres_pry",
            mass=33.0,
            leg=0.63,
            hip_order="pry",
            hip_tilt_deg=10.0,
            foot="spheres",
            contacts="pair",
            keyframe="none",
            first_axis_offset=0.05,
        ),
        Humanoid(
            "heavy_motor",
            mass=90.0,
            leg=0.72,
            actuators="motor",
            keyframe="none",
            knee_forward=0.03,
            first_axis_offset=0.1,
            welded_sole=True,
        ),
    ]
