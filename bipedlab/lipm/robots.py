"""Robot descriptions for the LIPM pattern generator: leg geometry, joints, limits, default gait.

A :class:`Robot` is data only. A robot is *read*, not typed: :meth:`Robot.from_mjcf` reads any biped
from its MuJoCo model file (MJCF, or URDF through MuJoCo's loader; see
:mod:`bipedlab.lipm.robot_model` for what is detected), and the built-in names (:func:`get_robot`) are
files too, except the paper's robot:

``af10``
    The paper's kid-size 21-DOF AF10, generated. The paper gives no dimensions beyond L1 = L2 (thigh =
    shank) and an ankle height L3, so we chose: thigh = shank = 0.15 m, ankle height 0.035 m, hip
    joints 0.03 m below the pelvis origin and 0.05 m apart (= the paper's step width 2x, so the feet
    walk under the hips), the CoM at the pelvis origin, 0.03 m above the hip joints (the paper: ~80 %
    of the mass is in the upper body), soles 0.12 x 0.06 m centred 0.01 m outboard of the ankles (so
    that feet 0.05 m apart leave a 0.01 m gap). The straight-leg CoM height is 0.365 m, and the
    paper's demo (z_c = 0.3 m, step 0.2 m, width 0.05 m, T_s = 0.34 s) is reachable with bent knees.
    Joint axes are the canonical ones (yaw +z, roll +x, pitch +y for both legs).

``op3``
    The ROBOTIS OP3 (``shared/models/robotis_op3/scene.xml``, ``$BIPEDLAB_OP3_XML`` or
    mujoco-menagerie), read from its MJCF: hip yaw axes at y = +/-0.035 m in ``body_link``, the hip
    roll/pitch axes crossing 0.0285 m below (and 0.1 mm ahead of) the yaw axis, thigh 0.11015 m,
    shank 0.110 m, ankle axes crossing 0.0305 m above the sole, sole 0.127 x 0.078 m centred 12.5 mm
    outboard of the ankle; joint names and signs are the MJCF's. Its layout fits the closed-form IK.

``t1``
    The Booster T1 (``shared/models/booster_t1/scene.xml``, ``$BIPEDLAB_T1_XML`` or
    mujoco-menagerie): hips pitch-roll-yaw with offsets between the axes, so its IK is the general
    Newton solver (:mod:`bipedlab.lipm.leg_ik`).

Gait defaults of a robot read from a file are derived from the model (:func:`derive_gait`); the rules
are calibrated so that the OP3 gets the gait it was validated with in MuJoCo.

Frames: the pelvis frame has x forward, y left, z up; every joint is at zero when the legs hang
straight below the level pelvis (the model's zero pose).
"""

from __future__ import annotations

import functools
import itertools
import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from bipedlab._io import atomic_write
from bipedlab.errors import ModelNotFoundError, ParameterError, check_range
from bipedlab.lipm.leg_ik import LegChain, chain_fk, solve_chain_ik
from bipedlab.lipm.pendulum import GRAVITY

LEG_JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
"""The six leg joints in the closed-form IK's chain order, from the pelvis to the foot."""

CANONICAL_AXES = (
    (0.0, 0.0, 1.0),
    (1.0, 0.0, 0.0),
    (0.0, 1.0, 0.0),
    (0.0, 1.0, 0.0),
    (0.0, 1.0, 0.0),
    (1.0, 0.0, 0.0),
)
"""Axis of each leg joint of :data:`LEG_JOINTS` in the straight-leg pelvis frame for the *canonical*
angle convention."""

_ROLE_AXIS = dict(zip(LEG_JOINTS, CANONICAL_AXES))
_ROLE_DIRECTION = {role: "xyz"[int(np.argmax(axis))] for role, axis in _ROLE_AXIS.items()}


@dataclass(frozen=True)
class StepLimits:
    """What one step may do, measured in the stance foot's frame.

    Attributes
    ----------
    max_length : float
        Largest forward displacement of the landing foot from the stance foot, m.
    max_backward : float
        Largest backward displacement, m (>= 0).
    min_width : float
        Smallest lateral distance between the ankles, m: below it the soles overlap.
    max_width : float
        Largest lateral distance between the ankles, m.
    max_turn : float
        Largest yaw of the landing foot relative to the stance foot, rad.
    """

    max_length: float
    max_backward: float
    min_width: float
    max_width: float
    max_turn: float


@dataclass(frozen=True)
class GaitDefaults:
    """Gait parameters of a walk (a robot's defaults live in :attr:`Robot.gait`).

    Attributes
    ----------
    step_length : float
        Steady step length 2y: forward distance between consecutive footprints, m.
    step_width : float
        Step width 2x: lateral distance between the ankles, m.
    single_support : float
        T_s, duration of a single-support phase, s.
    double_support : float
        T_d, duration of the double support between steps, s (0: the paper's instantaneous exchange).
    com_height : float
        z_c, constant CoM height above the ground, m.
    step_height : float
        Lift of the swing foot's sole at mid-swing, m.
    start_shift : float
        Double support at the start, during which the ZMP shifts onto the first stance foot, s.
    stop_shift : float
        Double support at the end, during which the ZMP returns to the middle of the feet, s.
    settle : float
        Standing time after the stop shift while the CoM settles, s.
    rate : float
        Sampling (control) rate, Hz.
    """

    step_length: float
    step_width: float
    single_support: float
    double_support: float
    com_height: float
    step_height: float
    start_shift: float
    stop_shift: float
    settle: float
    rate: float

    def with_(self, **changes) -> GaitDefaults:
        """A copy with the given fields changed; ``None`` values keep the current value.

        Parameters
        ----------
        **changes
            Field names and new values (m, s, Hz as the fields), e.g. ``step_length=0.05``.

        Returns
        -------
        GaitDefaults
            The new gait (not checked against a robot: see :meth:`Robot.check_gait`).
        """
        return replace(self, **{k: v for k, v in changes.items() if v is not None})


ROLE_AXIS_TOLERANCE = math.radians(60.0)
"""Largest angle between a joint's axis and the pelvis axis of its role (x roll, y pitch, z yaw) at
the zero pose: a tilted axis (the Berkeley Humanoid's hips at 45 deg, the Apollo's at 35 deg) keeps
its role by its dominant direction."""

_HIP_ORDERS = tuple(itertools.permutations(("hip_yaw", "hip_roll", "hip_pitch")))


def joint_roles(axes) -> tuple[str, ...]:
    """The role (:data:`LEG_JOINTS`) of each of a leg's six joints, pelvis to foot.

    The first three joints are the hip, the fourth the knee, the last two the ankle. Within the hip
    the roles yaw (z), roll (x) and pitch (y) go to the three axes by the assignment that aligns them
    best with the pelvis axes (the largest sum of ``|cos|``; a tie, as two hip axes 45 deg from both
    x and z, goes to the order yaw, roll, pitch from the pelvis), and likewise pitch and roll within
    the ankle, in either order; the knee is a pitch axis. Every axis may point either way and be
    tilted up to :data:`ROLE_AXIS_TOLERANCE` from its role's axis.

    Parameters
    ----------
    axes : array_like
        (6, 3) joint axes in the pelvis frame at the zero pose (x forward, y left, z up).

    Returns
    -------
    tuple of str
        Six names from :data:`LEG_JOINTS` (``"hip_yaw"``, ..., ``"ankle_roll"``).

    Raises
    ------
    ParameterError
        When an axis is farther than :data:`ROLE_AXIS_TOLERANCE` from the axis of every role its
        place in the leg allows.
    """
    a = np.asarray(axes, dtype=float).reshape(6, 3)
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    cos = np.abs(a)  # |cos| with x, y, z
    column = {role: "xyz".index(_ROLE_DIRECTION[role]) for role in LEG_JOINTS}

    def best(indices, orders):
        scored = [
            (round(sum(cos[i, column[r]] for i, r in zip(indices, o)), 9), -k, o)
            for k, o in enumerate(orders)
        ]
        return max(scored)[2]

    roles = list(best((0, 1, 2), _HIP_ORDERS))
    roles.append("knee")
    roles += best((4, 5), (("ankle_pitch", "ankle_roll"), ("ankle_roll", "ankle_pitch")))
    limit = math.cos(ROLE_AXIS_TOLERANCE)
    for i, role in enumerate(roles):
        if cos[i, column[role]] < limit - 1e-12:
            raise ParameterError(
                f"joint_axes[{i}]",
                tuple(float(v) for v in a[i].round(4)),
                f"a {role.replace('_', ' ')} axis within "
                f"{math.degrees(ROLE_AXIS_TOLERANCE):.0f} deg of the pelvis {_ROLE_DIRECTION[role]}"
                " axis at the zero pose (joints 1-3: the hip, 4: the knee, 5-6: the ankle)",
            )
    return tuple(roles)


@dataclass(frozen=True)
class Robot:
    """A biped's legs as the pattern generator and IK need them.

    Lengths in m, angles in rad; vectors are given for the **left** leg in the pelvis frame (x forward,
    y left, z up) and mirrored in y for the right leg. The exact geometry of a robot read from a file
    is :attr:`legs` (both legs' joint axes and anchors); the scalar lengths are then those of the
    nearest closed-form leg (exact when :attr:`closed_form`).

    Attributes
    ----------
    name : str
        Identifier (``af10``, ``op3``, ``t1``, a file's stem).
    thigh : float
        Hip centre to knee axis, m (the paper's L1).
    shank : float
        Knee axis to ankle centre, m (the paper's L2).
    ankle_height : float
        Ankle centre (where the pitch and roll axes cross, or come closest) to the sole, m (L3).
    hip_yaw_origin : tuple[float, float, float]
        A point of the left leg's first hip axis (the yaw axis for a closed-form leg), m.
    hip_offset : tuple[float, float, float]
        From that point to the hip centre (where the hip axes cross), m.
    com_offset : tuple[float, float, float]
        The whole-body CoM in the pelvis frame, m (taken constant: the LIPM's point mass).
    foot_length, foot_width : float
        Sole rectangle, m.
    sole_center : tuple[float, float]
        Centre of the left sole relative to the ankle's ground projection, foot frame, m.
    joint_names : tuple[str, ...]
        The 12 leg joints: left leg then right leg, each pelvis to foot.
    joint_axes : tuple[tuple[float, float, float], ...]
        Axis of each joint in the straight-leg pelvis frame: joint angle q turns by q about it (the
        model's own convention).
    joint_lower, joint_upper : tuple[float, ...]
        Joint limits in that convention, rad.
    limits : StepLimits
        Per-step limits.
    gait : GaitDefaults
        Default gait parameters.
    mass : float
        Total mass, kg (informative: the LIPM does not need it).
    legs : tuple[LegChain, LegChain] or None
        Exact leg geometry (from a model file); ``None``: the closed-form leg of the scalar lengths.
    source : str
        The model file read, or ``"generated"``.
    base_body : str
        The model's floating-base (pelvis/trunk) body.
    servos : tuple
        The 12 servos (:class:`bipedlab.lipm.servos.Servo`) that drive the legs in simulation: the
        model's position servos, or bipedlab's joint PD (``source="derived"``) where the model has
        torque motors, no actuator or servos too weak to hold it up (:mod:`bipedlab.lipm.servos`);
        a profile may replace them.
    standing_com_height : float or None
        CoM height above the soles in the standing pose (:attr:`standing_pose`), m.
    foot_contacts : tuple[tuple[str, ...], tuple[str, ...]]
        Each foot's floor-contact geoms, described (:mod:`bipedlab.lipm.soles`).
    standing_pose : str
        Where the standing pose comes from: ``"keyframe NAME"`` (the model's, when it stands) or
        ``"derived"`` (the legs by IK at the gait's CoM height, soles level under the hips).
    standing_joints : tuple[float, ...]
        The standing pose's 12 leg joint angles, rad (model convention); every simulation starts
        from it.
    standing_note : str
        Why a derived standing pose: ``"no keyframe"``, or why the model's keyframe does not stand.
    """

    name: str
    thigh: float
    shank: float
    ankle_height: float
    hip_yaw_origin: tuple[float, float, float]
    hip_offset: tuple[float, float, float]
    com_offset: tuple[float, float, float]
    foot_length: float
    foot_width: float
    sole_center: tuple[float, float]
    joint_names: tuple[str, ...]
    joint_axes: tuple[tuple[float, float, float], ...]
    joint_lower: tuple[float, ...]
    joint_upper: tuple[float, ...]
    limits: StepLimits
    gait: GaitDefaults
    mass: float = 0.0
    legs: tuple[LegChain, LegChain] | None = None
    source: str = "generated"
    base_body: str = ""
    servos: tuple = ()
    standing_com_height: float | None = None
    foot_contacts: tuple = ()
    standing_pose: str = ""
    standing_joints: tuple = ()
    standing_note: str = ""
    _signs: np.ndarray = field(init=False, repr=False, compare=False)
    _roles: tuple[str, ...] = field(init=False, repr=False, compare=False)
    _chains: tuple[LegChain, LegChain] = field(init=False, repr=False, compare=False)
    _closed_form: bool = field(init=False, repr=False, compare=False)
    _knee_straight: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if len(self.joint_names) != 12 or len(self.joint_axes) != 12:
            raise ParameterError("joint_names", self.joint_names, "12 names and 12 axes")
        roles = joint_roles(self.joint_axes[:6])
        if joint_roles(self.joint_axes[6:]) != roles:
            raise ParameterError("joint_axes", self.joint_axes, "the same joint order in both legs")
        signs = [
            float(np.sign(np.dot(a, _ROLE_AXIS[roles[i % 6]])))
            for i, a in enumerate(self.joint_axes)
        ]
        object.__setattr__(self, "_signs", np.array(signs))
        object.__setattr__(self, "_roles", roles)
        canonical = self._canonical_chains()
        chains = self.legs if self.legs is not None else canonical
        object.__setattr__(self, "_chains", chains)
        object.__setattr__(
            self,
            "_closed_form",
            roles == LEG_JOINTS and (self.legs is None or _same_kinematics(chains, canonical)),
        )
        object.__setattr__(self, "_knee_straight", self._straight_knees())

    def _straight_knees(self) -> np.ndarray:
        """(2,) the knee angle of each leg at which the hip centre and the ankle centre are farthest
        apart (the straight leg, the IK's branch boundary), the hip joints at zero."""
        k = self._roles.index("knee")
        out = []
        for side, chain in zip((1.0, -1.0), self._chains):
            hip = (np.asarray(self.hip_yaw_origin) + np.asarray(self.hip_offset)) * [1, side, 1]
            ankle = np.asarray(chain.sole) + chain.sole_matrix[:, 2] * self.ankle_height
            w, a = chain.axis_array[k], chain.anchor_array[k]
            w = w / np.linalg.norm(w)
            u, v = hip - a, ankle - a
            u, v = u - w * (w @ u), v - w * (w @ v)
            out.append(float(np.arctan2(w @ np.cross(v, -u), v @ -u)))
        return np.array(out)

    def _canonical_chains(self) -> tuple[LegChain, LegChain]:
        """The closed-form leg of the scalar lengths as two chains (left, right)."""
        out = []
        for side, names, axes in (
            (1.0, self.joint_names[:6], self.joint_axes[:6]),
            (-1.0, self.joint_names[6:], self.joint_axes[6:]),
        ):
            m = np.array([1.0, side, 1.0])
            origin = np.asarray(self.hip_yaw_origin) * m
            hip = origin + np.asarray(self.hip_offset) * m
            down = np.array([0.0, 0.0, -1.0])
            knee = hip + self.thigh * down
            ankle = knee + self.shank * down
            anchors = [origin, hip, hip, knee, ankle, ankle]
            sole = ankle + self.ankle_height * down
            out.append(
                LegChain(
                    tuple(names),
                    tuple(tuple(map(float, a)) for a in anchors),
                    tuple(tuple(map(float, a)) for a in axes),
                    tuple(map(float, sole)),
                )
            )
        return out[0], out[1]

    @property
    def joint_signs(self) -> np.ndarray:
        """(12,) +1/-1: joint angle = sign * canonical angle of the joint's role (rotation about +z,
        +x, +y...)."""
        return self._signs

    @property
    def roles(self) -> tuple[str, ...]:
        """Role of each of a leg's six joints (:data:`LEG_JOINTS` names), pelvis to foot."""
        return self._roles

    def role_index(self, role: str) -> int:
        """Index within a leg (0-5) of the joint with ``role``.

        Parameters
        ----------
        role : str
            One of :data:`LEG_JOINTS`, e.g. ``"ankle_pitch"``.

        Returns
        -------
        int
            Its position in each leg's joints, pelvis to foot (add 6 for the right leg in 12-vectors).

        Raises
        ------
        ValueError
            For a name that is not a role.
        """
        return self._roles.index(role)

    @property
    def knee_straight(self) -> np.ndarray:
        """(2,) left and right knee angle (model convention) that straightens the leg, rad: 0 for
        a leg whose thigh and shank line up at the zero pose; the knee flexes from it in the
        direction of :attr:`joint_signs`."""
        return self._knee_straight

    @property
    def chains(self) -> tuple[LegChain, LegChain]:
        """The exact geometry of the left and right legs (:class:`LegChain`)."""
        return self._chains

    @property
    def closed_form(self) -> bool:
        """Whether the closed-form IK is exact for this robot (hip yaw-roll-pitch with the roll and
        pitch axes crossing, a knee, ankle pitch-roll crossing, links along the leg)."""
        return self._closed_form

    @property
    def leg_length(self) -> float:
        """Thigh + shank, m: the largest hip-to-ankle distance."""
        return self.thigh + self.shank

    @property
    def hip_width(self) -> float:
        """Distance between the hip centres (:attr:`hip_yaw_origin` + :attr:`hip_offset`), m."""
        return 2.0 * abs(self.hip_yaw_origin[1] + self.hip_offset[1])

    @property
    def pelvis_to_sole(self) -> float:
        """Pelvis origin height above the soles with straight legs (the zero pose), m."""
        return -self._chains[0].sole[2]

    @property
    def straight_leg_com_height(self) -> float:
        """CoM height with straight legs, m: z_c must stay below it."""
        return self.pelvis_to_sole + self.com_offset[2]

    @property
    def min_com_height(self) -> float:
        """Lowest supported CoM height, m (hip-to-ankle distance 40 % of the leg: a deep crouch)."""
        return self.straight_leg_com_height - 0.6 * self.leg_length

    def check_gait(self, gait: GaitDefaults) -> GaitDefaults:
        """Check ``gait`` against this robot's limits.

        Checked: step length and width within :attr:`limits`, single support 0.05-5 s, double
        support 0-5 s, CoM height between the lowest the legs allow and the straight-leg height, and the
        remaining timing, height and rate fields.

        Parameters
        ----------
        gait : GaitDefaults
            The gait to check.

        Returns
        -------
        GaitDefaults
            ``gait`` itself.

        Raises
        ------
        ParameterError
            Naming the first field out of range and its range.
        """
        lim = self.limits
        check_range("step_length", gait.step_length, 0.0, lim.max_length, unit=f"m ({self.name})")
        check_range(
            "step_width",
            gait.step_width,
            lim.min_width,
            lim.max_width,
            unit=f"m ({self.name}: the soles overlap below {lim.min_width} m)",
        )
        check_range("single_support", gait.single_support, 0.05, 5.0, unit="s")
        check_range("double_support", gait.double_support, 0.0, 5.0, unit="s")
        check_range(
            "com_height",
            gait.com_height,
            round(self.min_com_height, 4),
            round(self.straight_leg_com_height, 4),
            high_open=True,
            unit=f"m ({self.name}'s straight-leg CoM height is "
            f"{self.straight_leg_com_height:.3f} m)",
        )
        check_range("step_height", gait.step_height, 0.0, round(0.4 * self.leg_length, 4), unit="m")
        check_range("start_shift", gait.start_shift, 0.05, 10.0, unit="s")
        check_range("stop_shift", gait.stop_shift, 0.05, 10.0, unit="s")
        check_range("settle", gait.settle, 0.0, 30.0, unit="s")
        check_range("rate", gait.rate, 10.0, 5000.0, unit="Hz")
        return gait

    @classmethod
    def from_mjcf(
        cls,
        path: str | os.PathLike | None = None,
        *,
        name: str | None = None,
        leg_joints: tuple[tuple[str, ...], tuple[str, ...]] | None = None,
        model=None,
        source: str | None = None,
    ) -> Robot:
        """Read a biped from its MJCF or URDF file (MuJoCo's loader); see
        :mod:`bipedlab.lipm.robot_model` for what is detected and :func:`derive_gait` for the gait.

        Parameters
        ----------
        path : path-like, optional
            The model file (a scene with a floor, for simulation).
        name : str, optional
            The robot's name (default: the model's ``model`` attribute or the file stem).
        leg_joints : (tuple[str, ...], tuple[str, ...]), optional
            Left and right leg joints, six each, pelvis to foot, when detection is ambiguous.
        model : mujoco.MjModel, optional
            A compiled model instead of ``path`` (``source`` says where it came from).

        Returns
        -------
        Robot
            The robot; its joint angles are the model's own (:attr:`joint_signs` relates them to the
            canonical axes).

        Raises
        ------
        ModelNotFoundError
            The file does not load or has no two 6-joint legs.
        OptionalDependencyError
            MuJoCo is not installed.
        """
        from bipedlab.lipm.robot_model import read_model

        desc = read_model(path, model=model, source=source, leg_joints=leg_joints)
        if name is None:
            name = _model_file_name(path) if path is not None else "robot"
        try:
            return _from_description(desc, name)
        except ParameterError as exc:  # a model whose legs bipedlab cannot describe
            raise ModelNotFoundError(f"{desc.source}: {exc}") from None

    def describe(self) -> dict:
        """What the robot is, as a JSON-ready dict.

        Returns
        -------
        dict
            Legs with joints (role, axis, anchor in the pelvis frame in m, limits in rad, servo and
            where it comes from: ``"model"`` or ``"derived"`` with the reason), foot contact geoms,
            link lengths (m), sole, mass (kg), CoM heights (m), the standing pose, whether the
            closed-form IK fits, and the derived gait and step limits.
        """
        legs = []
        for side, chain in zip(("left", "right"), self.chains):
            off = 0 if side == "left" else 6
            joints = []
            for i, jname in enumerate(chain.joint_names):
                servo = self.servos[off + i] if self.servos else None
                joints.append(
                    {
                        "name": jname,
                        "role": self.roles[i],
                        "axis": list(chain.axes[i]),
                        "anchor": list(chain.anchors[i]),
                        "lower": self.joint_lower[off + i],
                        "upper": self.joint_upper[off + i],
                        "servo": None
                        if servo is None
                        else {
                            "kind": servo.kind,
                            "kp": servo.kp,
                            "kv": servo.kv,
                            "torque_limit": servo.torque_limit
                            if math.isfinite(servo.torque_limit)
                            else None,
                            "armature": servo.armature,
                            "damping": servo.damping,
                            "source": servo.source,
                            "note": servo.note,
                        },
                    }
                )
            legs.append(
                {
                    "side": side,
                    "foot_body": chain.foot_body,
                    "foot_contacts": list(self.foot_contacts[off // 6])
                    if self.foot_contacts
                    else [],
                    "sole_point": list(chain.sole),
                    "sole_rotation": [list(row) for row in chain.sole_rotation],
                    "joints": joints,
                }
            )
        return {
            "name": self.name,
            "source": self.source,
            "base_body": self.base_body,
            "mass": self.mass,
            "ik": "closed form" if self.closed_form else "general (Newton)",
            "joint_order": list(self.roles),
            "thigh": self.thigh,
            "shank": self.shank,
            "leg_length": self.leg_length,
            "ankle_height": self.ankle_height,
            "hip_width": self.hip_width,
            "hip_offset": list(self.hip_offset),
            "sole": {
                "length": self.foot_length,
                "width": self.foot_width,
                "center": list(self.sole_center),
            },
            "com_offset": list(self.com_offset),
            "straight_leg_com_height": self.straight_leg_com_height,
            "standing_com_height": self.standing_com_height,
            "standing_pose": self.standing_pose,
            "standing_joints": list(self.standing_joints),
            "standing_note": self.standing_note,
            "gait": dict(vars(self.gait)),
            "step_limits": dict(vars(self.limits)),
            "legs": legs,
        }

    def to_urdf(self, path: str | os.PathLike | None = None) -> str:
        """A URDF of the trunk and legs (kinematics, limits, soles as boxes, the whole mass in the
        trunk) for RViz, Pinocchio and placo; see :func:`bipedlab.lipm.urdf.robot_urdf`.

        Parameters
        ----------
        path : path-like, optional
            Also write it there.

        Returns
        -------
        str
            The URDF text.
        """
        from bipedlab.lipm.urdf import robot_urdf

        text = robot_urdf(self)
        if path is not None:
            atomic_write(path, text)
        return text


def _same_kinematics(a: tuple[LegChain, LegChain], b: tuple[LegChain, LegChain]) -> bool:
    """Whether two leg pairs put their soles at the same poses (random angles, 1e-12 m)."""
    q = np.random.default_rng(0).uniform(-0.8, 0.8, (16, 6))
    for ca, cb in zip(a, b):
        pa, ra = chain_fk(ca, q)
        pb, rb = chain_fk(cb, q)
        if not (
            np.allclose(pa, pb, atol=1e-12, rtol=0) and np.allclose(ra, rb, atol=1e-12, rtol=0)
        ):
            return False
    return True


def _limits_in_model_convention(signs, lower, upper) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Canonical joint limits -> limits of q = sign * q_canonical."""
    lo = [lower[i % 6] if s > 0 else -upper[i % 6] for i, s in enumerate(signs)]
    hi = [upper[i % 6] if s > 0 else -lower[i % 6] for i, s in enumerate(signs)]
    return tuple(lo), tuple(hi)


# Canonical soft limits (hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll), rad. Canonical
# pitch is about +y, so hip flexion and ankle dorsiflexion are negative and knee flexion is positive.
# They bound joints that a model file leaves unlimited (the OP3's).
_CANONICAL_LOWER = (-1.2, -0.6, -1.9, 0.0, -1.3, -0.6)
_CANONICAL_UPPER = (1.2, 0.6, 1.0, 2.6, 1.3, 0.6)
_CANONICAL_RANGE = dict(zip(LEG_JOINTS, zip(_CANONICAL_LOWER, _CANONICAL_UPPER)))


# ---------------------------------------------------------------------------------------------
# Gait defaults from a model.

STANCE_EXTENSION = 0.78
"""Hip-to-ankle distance standing, as a share of the leg length: knees bent enough that the walk's
longest reach (the capture step) stays below ~90 % of the leg. Raised in steps of 0.02 (up to
:data:`MAX_STANCE_EXTENSION`) while a stance joint would use more than :data:`STANCE_RANGE_USE` of
its range toward a limit (the T1's ankles: 0.87 rad of dorsiflexion)."""

MAX_STANCE_EXTENSION = 0.92
"""Straightest stance the rule above picks."""

STANCE_RANGE_USE = 0.55
"""Largest share of a joint's range (from zero toward the limit) the standing pose may use."""

STEP_LENGTH_RATIO = 0.36
"""Steady step length per unit leg length."""

STEP_HEIGHT_RATIO = 0.14
"""Swing-foot lift per unit leg length."""

PENDULUM_FACTOR = 2.0
"""Single support >= this many sqrt(leg / g): the leg's pendulum time."""

SWING_MARGIN = 2.0
"""Single support >= this many times the fastest swing the hip servo's torque allows."""

STEP_WIDTH_RATIO = 0.32
"""Widest step width per unit leg length (the OP3's hip width, 0.07 m on a 0.22 m leg): the lateral
sway, and with it the stance hip-roll torque per unit weight, grows with width over leg length (the
Booster T1's hips, 0.41 leg lengths apart, saturated its 30 N m hip-roll servos)."""

DOUBLE_SUPPORT_RATIO = 1.0 / 6.0
"""Double support per unit single support for a robot whose ankle can hold the CoP anywhere on the
sole (see :func:`derive_gait` for weaker ankles)."""


def _round(value: float, step: float) -> float:
    return round(round(value / step) * step, 6)


def derive_gait(
    leg_length: float,
    hip_width: float,
    com_height: float,
    swing_time: float = 0.0,
    *,
    ankle_reach: float = 1.0,
) -> GaitDefaults:
    """Default gait of a robot from its model, by these rules (lengths in m, times in s):

    * ``com_height``: given (the CoM at :data:`STANCE_EXTENSION` of the leg, see
      :meth:`Robot.from_mjcf`);
    * ``step_length`` = :data:`STEP_LENGTH_RATIO` x leg, to 5 mm;
    * ``step_width`` = the hip width (the feet walk under the hips), but at most
      :data:`STEP_WIDTH_RATIO` x leg, to 5 mm;
    * ``single_support`` = max(:data:`PENDULUM_FACTOR` sqrt(leg / g), :data:`SWING_MARGIN` x
      ``swing_time``), to 10 ms: no faster than the leg's pendulum, nor than its servos can swing it;
    * ``double_support`` = :data:`DOUBLE_SUPPORT_RATIO` x single support / ``ankle_reach``, to 10 ms:
      an ankle that can hold the CoP only on part of the sole (``ankle_reach`` < 1) leaves single
      support less room to correct, so the walk spends proportionally longer on both feet;
    * ``step_height`` = :data:`STEP_HEIGHT_RATIO` x leg, to 5 mm;
    * 0.5 s start and stop shifts and settling, 100 Hz.

    Parameters
    ----------
    leg_length : float
        Thigh + shank, m.
    hip_width : float
        m.
    com_height : float
        z_c, m.
    swing_time : float
        Shortest time the hip servo can swing the leg through one step's angle (bang-bang at its
        torque limit, see :func:`swing_time`), s.
    ankle_reach : float
        How far the ankle-pitch servo can move the CoP from the ankle in single support, its torque
        limit over m g, as a share of the sole's longer half (at most 1; the OP3 1, the T1 0.58).

    Returns
    -------
    GaitDefaults
        The gait, every field rounded as above.
    """
    single = max(PENDULUM_FACTOR * math.sqrt(leg_length / GRAVITY), SWING_MARGIN * swing_time)
    single = _round(single, 0.01)
    reach = min(1.0, max(ankle_reach, 0.1))
    return GaitDefaults(
        step_length=_round(STEP_LENGTH_RATIO * leg_length, 0.005),
        step_width=_round(min(hip_width, STEP_WIDTH_RATIO * leg_length), 0.005),
        single_support=single,
        double_support=_round(DOUBLE_SUPPORT_RATIO * single / reach, 0.01),
        com_height=round(com_height, 4),
        step_height=_round(STEP_HEIGHT_RATIO * leg_length, 0.005),
        start_shift=0.5,
        stop_shift=0.5,
        settle=0.5,
        rate=100.0,
    )


def swing_time(angle: float, inertia: float, torque: float) -> float:
    """Fastest rest-to-rest rotation of ``inertia`` by ``angle`` under a torque limit.

    Full torque half way, full braking after: t = 2 sqrt(angle inertia / torque).

    Parameters
    ----------
    angle : float
        Rotation, rad (its sign is ignored).
    inertia : float
        Inertia about the joint, kg m^2.
    torque : float
        Torque limit, N m.

    Returns
    -------
    float
        The time, s; 0 when the torque is not a positive finite number (no limit known).
    """
    if not (torque > 0 and math.isfinite(torque)):
        return 0.0
    return 2.0 * math.sqrt(abs(angle) * inertia / torque)


def derive_limits(
    leg_length: float, hip_width: float, foot_width: float, sole_offset: float
) -> StepLimits:
    """Per-step limits from the leg.

    Forward 0.55 leg, backward 0.18 leg; width from the soles not overlapping (inner edges 10 % of a
    foot width apart) to the hip width + 0.23 leg; turn 0.3 rad. Lengths rounded to 5 mm.

    Parameters
    ----------
    leg_length : float
        Thigh + shank, m.
    hip_width : float
        Lateral distance between the hips, m.
    foot_width : float
        Sole width, m.
    sole_offset : float
        Outward offset of the sole centre from the ankle, m.

    Returns
    -------
    StepLimits
    """
    min_width = _round(foot_width - 2.0 * sole_offset + 0.1 * foot_width, 0.005)
    return StepLimits(
        max_length=_round(0.55 * leg_length, 0.005),
        max_backward=_round(0.18 * leg_length, 0.005),
        min_width=min_width,
        max_width=_round(max(hip_width, min_width) + 0.23 * leg_length, 0.005),
        max_turn=0.3,
    )


def _line_point(anchor, axis, target) -> np.ndarray:
    """The point of the line (anchor, axis) nearest ``target``."""
    a, u = np.asarray(anchor), np.asarray(axis)
    return a + u * float(np.dot(np.asarray(target) - a, u))


def _nearest_point(lines) -> np.ndarray:
    """Least-squares point nearest to lines (anchor, unit axis): their crossing when they cross."""
    a = np.zeros((3, 3))
    b = np.zeros(3)
    for p, u in lines:
        proj = np.eye(3) - np.outer(u, u)
        a += proj
        b += proj @ p
    return np.linalg.lstsq(a, b, rcond=None)[0]


def _from_description(desc, name: str) -> Robot:
    """A :class:`Robot` from a :class:`bipedlab.lipm.robot_model.ModelDescription`."""
    left = desc.legs[0]
    anchors, axes = left.anchor_array, left.axis_array
    roles = joint_roles(axes)
    idx = {r: i for i, r in enumerate(roles)}
    hip_joints = [i for i in range(3)]
    crossing = (
        [i for i in hip_joints if roles[i] != "hip_yaw"] if roles[0] == "hip_yaw" else hip_joints
    )
    hip = _nearest_point([(anchors[i], axes[i]) for i in crossing])
    origin = anchors[0]
    knee_point = _line_point(anchors[3], axes[3], hip)
    ankle = _nearest_point(
        [
            (anchors[idx["ankle_pitch"]], axes[idx["ankle_pitch"]]),
            (anchors[idx["ankle_roll"]], axes[idx["ankle_roll"]]),
        ]
    )
    thigh = float(np.linalg.norm(hip - knee_point))
    shank = float(np.linalg.norm(ankle - _line_point(anchors[3], axes[3], ankle)))
    # Along the sole frame (the pelvis frame at the zero pose for a level sole).
    to_sole = left.sole_matrix.T
    sole = to_sole @ np.asarray(left.sole)
    ankle_height = float((to_sole @ ankle)[2] - sole[2])
    x0, x1, y0, y1 = desc.sole_rect
    sole_center = (
        round(float((x0 + x1) / 2 - sole[0]), 9),
        round(float((y0 + y1) / 2 - sole[1]), 9),
    )
    names = left.joint_names + desc.legs[1].joint_names
    all_axes = tuple(left.axes) + tuple(desc.legs[1].axes)
    # Unlimited joints get the canonical soft limits (in the model's sign convention).
    lower, upper = [], []
    for i, (lo, hi) in enumerate(zip(desc.lower, desc.upper)):
        role = roles[i % 6]
        sign = float(np.sign(np.dot(all_axes[i], _ROLE_AXIS[role])))
        c_lo, c_hi = _CANONICAL_RANGE[role]
        lower.append(lo if lo is not None else (c_lo if sign > 0 else -c_hi))
        upper.append(hi if hi is not None else (c_hi if sign > 0 else -c_lo))
    hip_width = 2.0 * abs(hip[1])
    leg = thigh + shank
    foot_width = y1 - y0
    limits = derive_limits(leg, hip_width, foot_width, abs(sole_center[1]))
    placeholder = GaitDefaults(0.0, hip_width, 0.3, 0.05, 0.0, 0.0, 0.5, 0.5, 0.5, 100.0)
    robot = Robot(
        name=name,
        thigh=round(thigh, 9),
        shank=round(shank, 9),
        ankle_height=round(ankle_height, 9),
        hip_yaw_origin=tuple(round(float(v), 9) for v in origin),
        hip_offset=tuple(round(float(v), 9) for v in hip - origin),
        com_offset=(0.0, 0.0, 0.0),
        foot_length=round(x1 - x0, 9),
        foot_width=round(foot_width, 9),
        sole_center=sole_center,
        joint_names=names,
        joint_axes=all_axes,
        joint_lower=tuple(lower),
        joint_upper=tuple(upper),
        limits=limits,
        gait=placeholder,
        mass=desc.mass,
        legs=desc.legs,
        source=desc.source,
        base_body=desc.base_body,
        servos=desc.servos,
        foot_contacts=desc.foot_contacts,
    )
    _check_six_dof(robot)
    # The stance: level soles under the hips, hip-to-ankle STANCE_EXTENSION of the leg. The CoM
    # offset is the whole body's CoM in that stance; z_c follows from it (two passes: the legs'
    # mass moves a little as the knees bend).
    from bipedlab.lipm.robot_model import joint_inertias, pose_com

    lower_a, upper_a = np.asarray(lower), np.asarray(upper)
    extension = STANCE_EXTENSION
    while True:
        hip_height = float(-hip[2]) + extension * leg + ankle_height  # pelvis above the soles
        q = _stance(robot, hip_height)
        with np.errstate(divide="ignore", invalid="ignore"):
            use = np.where(q < 0, q / lower_a, np.where(q > 0, q / upper_a, 0.0))
        if np.nanmax(use) <= STANCE_RANGE_USE or extension >= MAX_STANCE_EXTENSION - 1e-9:
            break
        extension = round(extension + 0.02, 2)
    com = pose_com(desc, q)
    com_height = hip_height + float(com[2])
    inertias = joint_inertias(desc, q)
    servos = _drive_servos(robot, desc, q, inertias)
    step = STEP_LENGTH_RATIO * leg
    reach = extension * leg
    hip_pitch = idx["hip_pitch"]
    torque = servos[hip_pitch].torque_limit
    t_swing = swing_time(2.0 * math.asin(min(1.0, 0.5 * step / reach)), inertias[hip_pitch], torque)
    ankle = servos[idx["ankle_pitch"]].torque_limit
    half_sole = max(x1 - sole[0], sole[0] - x0)
    reach = ankle / (desc.mass * GRAVITY * half_sole) if desc.mass > 0 else 1.0
    gait = derive_gait(leg, hip_width, com_height, t_swing, ankle_reach=reach)
    if desc.standing_pose:  # the model's keyframe stands
        key = desc.home_qpos
        model = desc.model
        adr = [int(model.jnt_qposadr[model.joint(n).id]) for n in names]
        standing = (desc.standing_pose, tuple(float(key[a]) for a in adr), desc.standing_com_height)
    else:
        standing = ("derived", tuple(float(v) for v in q), gait.com_height)
    note = ""
    if not desc.standing_pose:
        note = f"{desc.keyframe}: {desc.keyframe_problem}" if desc.keyframe else "no keyframe"
    return replace(
        robot,
        com_offset=tuple(round(float(v), 6) for v in com),
        gait=gait,
        servos=servos,
        standing_pose=standing[0],
        standing_joints=standing[1],
        standing_com_height=standing[2],
        standing_note=note,
    )


def _drive_servos(robot: Robot, desc, q: np.ndarray, inertias: np.ndarray) -> tuple:
    """The servos that drive the legs: the model's, when all twelve are position servos strong
    enough to hold the robot up; else bipedlab's PD on all twelve (a consistent set), from the
    loads of the stance ``q`` (:mod:`bipedlab.lipm.servos`)."""
    from bipedlab.lipm.servos import derive_servo, stance_loads, too_weak

    weight = desc.mass * GRAVITY
    x0, x1, y0, y1 = desc.sole_rect
    loads = np.concatenate(
        [
            stance_loads(chain, q[6 * leg : 6 * leg + 6], rect, weight)[0]
            for leg, (chain, rect) in enumerate(
                zip(robot.chains, ((x0, x1, y0, y1), (x0, x1, -y1, -y0)))
            )
        ]
    )
    notes = []
    for servo, load in zip(desc.servos, loads):
        if servo.kind == "position":
            weak = too_weak(servo, float(load))
            notes.append(
                f"position servo kp {servo.kp:g} too weak: {load:.3g} N m on one leg needs "
                f"{load / servo.kp:.2f} rad of error"
                if weak
                else ""
            )
        else:
            notes.append(
                {"none": "no actuator", "motor": "torque motor"}.get(
                    servo.kind, f"{servo.kind} actuator"
                )
            )
    if not any(notes):
        return tuple(desc.servos)
    first = next(i for i, n in enumerate(notes) if n)
    out = []
    for k, (servo, note) in enumerate(zip(desc.servos, notes)):
        out.append(
            derive_servo(
                servo,
                float(loads[k]),
                float(inertias[k]),
                weight * robot.leg_length,
                float(desc.model.opt.timestep),
                note or f"with the set ({desc.servos[first].joint}: {notes[first].split(':')[0]})",
            )
        )
    return tuple(out)


def _check_six_dof(robot: Robot) -> None:
    """Refuse a leg whose six axes cannot set the sole's position and orientation (a singular
    Jacobian with the knee bent)."""
    for side, chain in zip(("left", "right"), robot.chains):
        q = np.zeros(6)
        q[robot.role_index("knee")] = 0.6 * robot.joint_signs[robot.role_index("knee")]
        _, _, jac = chain_fk(chain, q[None], jacobian=True)
        scaled = jac[0].copy()
        scaled[:3] /= max(robot.leg_length, 1e-9)  # metres per leg length, like the radians
        sv = np.linalg.svd(scaled, compute_uv=False)
        if sv[-1] < 1e-6 * sv[0]:
            raise ParameterError(
                f"{side} leg",
                chain.joint_names,
                "six joint axes that can set the sole's position and orientation (these span "
                "fewer than six directions)",
            )


def _stance(robot: Robot, pelvis_height: float) -> np.ndarray:
    """(12,) joint angles of the level stance with the pelvis ``pelvis_height`` above the soles."""
    out = []
    for leg, chain in enumerate(robot.chains):
        sole = np.array([chain.sole[0], chain.sole[1], -pelvis_height])
        seed = np.zeros((1, 6))
        seed[0, 3] = 0.8 * robot.joint_signs[6 * leg + robot.role_index("knee")]  # knee forward
        q, res = solve_chain_ik(chain, sole[None], np.eye(3)[None], seed)
        if res[0] > 1e-9:
            raise ParameterError("stance", pelvis_height, "a pelvis height the legs reach")
        out.append(q[0])
    return np.concatenate(out)


def _joint_names(prefix_left: str, prefix_right: str, names: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(prefix_left + n for n in names) + tuple(prefix_right + n for n in names)


def _af10() -> Robot:
    axes = CANONICAL_AXES * 2
    signs = [1.0] * 12
    lower, upper = _limits_in_model_convention(signs, _CANONICAL_LOWER, _CANONICAL_UPPER)
    return Robot(
        name="af10",
        thigh=0.15,
        shank=0.15,
        ankle_height=0.035,
        hip_yaw_origin=(0.0, 0.025, 0.0),
        hip_offset=(0.0, 0.0, -0.03),
        com_offset=(0.0, 0.0, 0.0),
        foot_length=0.12,
        foot_width=0.06,
        sole_center=(0.0, 0.01),
        joint_names=_joint_names("l_", "r_", LEG_JOINTS),
        joint_axes=axes,
        joint_lower=lower,
        joint_upper=upper,
        limits=StepLimits(
            max_length=0.26, max_backward=0.08, min_width=0.045, max_width=0.14, max_turn=0.35
        ),
        gait=GaitDefaults(
            step_length=0.2,
            step_width=0.05,
            single_support=0.34,
            double_support=0.0,
            com_height=0.3,
            step_height=0.04,
            start_shift=0.5,
            stop_shift=0.5,
            settle=0.5,
            rate=100.0,
        ),
        mass=3.0,
    )


def _builtin_file(name: str) -> Robot:
    from bipedlab.lipm.robot_model import load_builtin

    model, source = load_builtin(name)
    return Robot.from_mjcf(name=name, model=model, source=source)


ROBOT_NAMES = ("af10", "op3", "t1")
"""Names accepted by :func:`get_robot` (``op3`` and ``t1`` are read from their model files)."""

MODEL_SUFFIXES = (".xml", ".urdf", ".mjcf")
"""File name endings :func:`get_robot` reads as a model file."""


@functools.lru_cache(maxsize=16)
def _cached(key: str, mtime_ns: int) -> Robot:
    if key == "af10":
        return _af10()
    if key in ROBOT_NAMES:
        return _builtin_file(key)
    return Robot.from_mjcf(key)


def get_robot(name: str | os.PathLike | Robot) -> Robot:
    """A robot by built-in name or model file; a :class:`Robot` is returned unchanged.

    Parameters
    ----------
    name : str, path-like or Robot
        A built-in name (``af10``, ``op3``, ``t1``; case-insensitive) or an MJCF/URDF path. Files
        are read once per version.

    Returns
    -------
    Robot

    Raises
    ------
    ParameterError
        For an unknown name.
    ModelNotFoundError
        A model file is missing or cannot be read (an ``op3``/``t1`` model not found on this machine).
    """
    if isinstance(name, Robot):
        return name
    text = str(name).strip()
    key = text.lower()
    if key in ROBOT_NAMES:
        return _cached(key, 0)
    from bipedlab.lipm.robot_model import model_file

    p = Path(text).expanduser()
    try:
        exists = p.exists()
    except OSError:  # a name too long for the system: not a file
        exists = False
    if p.suffix.lower() in MODEL_SUFFIXES or exists:
        resolved = model_file(p).resolve()
        return _cached(str(resolved), resolved.stat().st_mtime_ns)
    raise ParameterError("robot", name, " or ".join(ROBOT_NAMES) + " or an MJCF/URDF file")


__all__ = [
    "CANONICAL_AXES",
    "LEG_JOINTS",
    "MODEL_SUFFIXES",
    "ROBOT_NAMES",
    "GaitDefaults",
    "Robot",
    "StepLimits",
    "derive_gait",
    "derive_limits",
    "get_robot",
    "joint_roles",
    "swing_time",
]


def _model_file_name(path) -> str:
    """A robot's name from its file: MJCF ``<mujoco model="...">`` or URDF ``<robot name="...">``
    with a trailing " scene" dropped ("op3 scene" -> "op3"), spaces as underscores; else the stem."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        return Path(str(path)).stem
    text = (root.get("model") or root.get("name") or "").strip()
    if text.lower().endswith(" scene"):
        text = text[: -len(" scene")]
    text = "_".join(text.split())
    return text or Path(str(path)).stem
