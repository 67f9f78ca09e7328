"""Leg kinematics: the paper's sagittal IK (eqs. 5-8) and a full 6-DOF analytic leg IK with its FK.

Chain of each leg, from the pelvis (canonical angles, see :data:`bipedlab.lipm.robots.CANONICAL_AXES`):

    R_thigh = Rz(q1) Rx(q2) Ry(q3)          hip yaw, hip roll, hip pitch
    R_shank = R_thigh Ry(q4)                 knee
    R_foot  = R_shank Ry(q5) Rx(q6)          ankle pitch, ankle roll

    hip   H = Y + Rz(q1) d                   Y on the yaw axis, d = Robot.hip_offset
    knee  K = H + R_thigh (0, 0, -thigh)
    ankle A = K + R_shank (0, 0, -shank)
    sole  S = A + R_foot (0, 0, -ankle_height)

The hip roll and pitch axes cross at H and the ankle axes at A, so given the sole pose the vector from
A to H seen in the foot frame gives the ankle roll, the knee and the ankle pitch in closed form (the
knee and ankle pitch by the paper's planar eqs. 5-6 in the leg plane), and the hip rotation
R_thigh = R_foot Rx(-q6) Ry(-q4 - q5) gives the three hip angles. When the yaw axis misses H (the OP3's
0.1 mm offset) H depends on q1: the closed form is repeated with the last q1 until it no longer
changes (a contraction by ``|d_xy| / leg`` ~ 5e-4, so 4 passes reach machine precision).

A leg whose layout does not fit (the Booster T1: hips pitch-roll-yaw with offsets between the axes,
ankle axes 12 mm apart) is solved by Newton's method on the exact chain read from its model
(:mod:`bipedlab.lipm.leg_ik`), seeded with this closed form applied to the nearest canonical leg
(same thigh, shank, hip centre, joints matched by role): the seed is within a few hundredths of a
radian, and Newton then converges quadratically to 1e-11 m. Forward kinematics always uses the exact
chain (:attr:`Robot.chains`).

Angles returned to and taken from callers are in the robot's own joint convention
(q = sign * q_canonical, :attr:`Robot.joint_signs`). The branch solved for: knee flexed (q4 >= 0),
hip above the ankle in the sole frame, ``|hip roll| < pi/2``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from bipedlab.errors import ParameterError, UnreachableError
from bipedlab.lipm.leg_ik import (
    chain_fk,
    chain_transforms,
    rotation_error,
    rotation_matrices,
    solve_chain_ik,
)
from bipedlab.lipm.robots import LEG_JOINTS, Robot

LEFT, RIGHT = 1, -1
"""Side codes: +1 the left leg, -1 the right leg."""

_REACH_TOL = 1e-12

UNREACHED_TOL = 1e-10
"""Sole pose error (m, rad) above which the general IK reports a target out of reach."""


def rot_x(a) -> np.ndarray:
    """Rotation matrices about x (right-handed: positive angles turn counter-clockwise seen from +x).

    Parameters
    ----------
    a : float or array_like
        Angles, rad, any shape (...).

    Returns
    -------
    numpy.ndarray
        (..., 3, 3) rotation matrices.
    """
    a = np.asarray(a, dtype=float)
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2
    )


def rot_y(a) -> np.ndarray:
    """Rotation matrices about y (right-handed: positive angles turn counter-clockwise seen from +y).

    Parameters
    ----------
    a : float or array_like
        Angles, rad, any shape (...).

    Returns
    -------
    numpy.ndarray
        (..., 3, 3) rotation matrices.
    """
    a = np.asarray(a, dtype=float)
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2
    )


def rot_z(a) -> np.ndarray:
    """Rotation matrices about z (right-handed: positive angles turn counter-clockwise seen from +z).

    Parameters
    ----------
    a : float or array_like
        Angles, rad, any shape (...).

    Returns
    -------
    numpy.ndarray
        (..., 3, 3) rotation matrices.
    """
    a = np.asarray(a, dtype=float)
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2
    )


class SagittalIK(NamedTuple):
    """Solution of the paper's planar leg (eqs. 5-8), angles in rad, measured from the foot upward.

    Attributes
    ----------
    shank_angle, thigh_angle : numpy.ndarray
        theta1 and theta2 of eqs. 3 and 5: inclinations of the shank (ankle to knee) and the thigh
        (knee to hip) from the vertical, positive leaning forward.
    ankle, knee, hip : numpy.ndarray
        Joint angles with the sole and the hip kept parallel to the ground: ankle = theta1,
        knee = theta2 - theta1, hip = -ankle - knee (eqs. 7-8). The canonical pitch angles of
        :mod:`bipedlab.lipm.kinematics` are their negatives (measured from the hip downward).
    """

    shank_angle: np.ndarray
    thigh_angle: np.ndarray
    ankle: np.ndarray
    knee: np.ndarray
    hip: np.ndarray


def sagittal_leg_ik(dx, dz, thigh: float, shank: float) -> SagittalIK:
    """The paper's sagittal two-link leg IK (eqs. 5-8), knee bent forward.

    With (dx, dz) the hip relative to the ankle (eq. 1), eq. 3 reads
    dx = L2 sin th1 + L1 sin th2, dz = L2 cos th1 + L1 cos th2, and for L1 = L2 eq. 5 gives

        th1 =  arccos(sqrt(dx^2 + dz^2) / (2 L1)) + arctan(dx / dz)
        th2 = -arccos(sqrt(dx^2 + dz^2) / (2 L1)) + arctan(dx / dz).

    For unequal links the two arccos terms become the triangle's angles at the ankle and at the hip
    (law of cosines); they coincide when L1 = L2.

    Parameters
    ----------
    dx, dz : array_like
        Hip position relative to the ankle, forward and up, m (dz > 0).
    thigh, shank : float
        L1 and L2, m.

    Returns
    -------
    SagittalIK
        Link inclinations and joint angles, rad, shape of ``dx``.

    Raises
    ------
    UnreachableError
        When the hip is farther than L1 + L2 or nearer than ``|L1 - L2|`` from the ankle, or not above it.
    """
    dx = np.asarray(dx, dtype=float)
    dz = np.asarray(dz, dtype=float)
    dist = np.hypot(dx, dz)
    bad = _out_of_reach(dist, dz, thigh, shank)
    if np.any(bad):
        i = int(np.flatnonzero(np.atleast_1d(bad))[0])
        raise UnreachableError(
            f"hip-to-ankle distance {np.atleast_1d(dist)[i]:.4f} m is outside the leg's "
            f"[{abs(thigh - shank):.4f}, {thigh + shank:.4f}] m (or the hip is not above the ankle)"
        )
    return _planar(dx, dz, thigh, shank)


def _out_of_reach(dist, dz, thigh: float, shank: float) -> np.ndarray:
    return (
        (dist > thigh + shank + _REACH_TOL) | (dist < abs(thigh - shank) - _REACH_TOL) | (dz <= 0)
    )


def _clip1(x):
    return np.minimum(np.maximum(x, -1.0), 1.0)  # np.clip is several times slower on arrays


def _planar(dx, dz, thigh: float, shank: float) -> SagittalIK:
    th1, th2, _, _ = _planar_parts(dx, dz, thigh, shank)
    ankle = th1
    knee = th2 - th1
    hip = -ankle - knee  # eq. 8: hip and sole parallel to the ground
    return SagittalIK(th1, th2, ankle, knee, hip)


def _planar_parts(dx, dz, thigh: float, shank: float):
    """Eq. 5 for any L1, L2: (th1, th2, cos th2, sin th2), the last two without trigonometry."""
    dist = np.sqrt(dx * dx + dz * dz)
    lean = np.arctan2(dx, dz)  # eq. 5's arctan(dx / dz), quadrant-safe
    cos_ankle = _clip1((shank * shank + dist * dist - thigh * thigh) / (2 * shank * dist))
    cos_hip = _clip1((thigh * thigh + dist * dist - shank * shank) / (2 * thigh * dist))
    th1 = lean + np.arccos(cos_ankle)  # eq. 5 (both arccos terms are arccos(d / 2 L1) if L1 = L2)
    th2 = lean - np.arccos(cos_hip)
    sin_hip = np.sqrt(1.0 - cos_hip * cos_hip)
    cos_lean, sin_lean = dz / dist, dx / dist
    return (
        th1,
        th2,
        cos_lean * cos_hip + sin_lean * sin_hip,
        sin_lean * cos_hip - cos_lean * sin_hip,
    )


def _leg_vectors(robot: Robot, side: int) -> tuple[np.ndarray, np.ndarray]:
    if side not in (LEFT, RIGHT):
        raise ParameterError("side", side, "+1 (left) or -1 (right)")
    mirror = np.array([1.0, float(side), 1.0])
    return np.asarray(robot.hip_yaw_origin) * mirror, np.asarray(robot.hip_offset) * mirror


def _signs(robot: Robot, side: int) -> np.ndarray:
    return robot.joint_signs[:6] if side == LEFT else robot.joint_signs[6:]


def _first_bad(mask: np.ndarray, steps, times) -> tuple[int, int | None, float | None]:
    i = int(np.flatnonzero(mask)[0])
    step = None if steps is None else int(np.asarray(steps).reshape(-1)[i])
    time = None if times is None else float(np.asarray(times).reshape(-1)[i])
    return i, step, time


def solve_leg_ik(
    robot: Robot,
    side: int,
    foot_position,
    foot_rotation=None,
    *,
    foot_yaw=None,
    steps=None,
    times=None,
    check_limits: bool = True,
) -> np.ndarray:
    """Joint angles that put a sole at a pose, for all poses at once (analytic 6-DOF leg IK).

    Parameters
    ----------
    robot : Robot
    side : int
        +1 left leg, -1 right leg.
    foot_position : array_like
        (n, 3) or (3,) sole point (the ankle's projection on the sole) in the pelvis frame, m.
    foot_rotation : array_like, optional
        (n, 3, 3) or (3, 3) sole orientation in the pelvis frame; default level, or ``foot_yaw``.
    foot_yaw : array_like, optional
        (n,) yaw of a level sole relative to the pelvis, rad (instead of ``foot_rotation``).
    steps, times : array_like, optional
        (n,) step index and time of each pose, only to say where an error occurred.
    check_limits : bool
        Raise when an angle leaves the robot's joint limits.

    Returns
    -------
    numpy.ndarray
        (n, 6) or (6,) joint angles in the robot's convention, in chain order (hip yaw, hip roll, hip
        pitch, knee, ankle pitch, ankle roll), rad.

    Raises
    ------
    UnreachableError
        For a pose out of reach or beyond a joint limit, naming the step and time when given.
    """
    pos = np.asarray(foot_position, dtype=float)
    single = pos.ndim == 1
    pos = pos.reshape(-1, 3)
    n = len(pos)
    # The sole rotation as nine contiguous (n,) arrays r[i][j]: cheaper than strided (n, 3, 3) views.
    if foot_rotation is not None:
        rot = np.broadcast_to(np.asarray(foot_rotation, dtype=float), (n, 3, 3))
        r = [[np.ascontiguousarray(rot[:, i, j]) for j in range(3)] for i in range(3)]
        yaw = np.arctan2(r[1][0], r[0][0])  # the sole's yaw: exact when the hip roll is zero
    else:
        yaw = (
            np.zeros(n)
            if foot_yaw is None
            else np.array(np.broadcast_to(np.asarray(foot_yaw, dtype=float), (n,)))
        )
        cf, sf, zero = np.cos(yaw), np.sin(yaw), np.zeros(n)
        r = [[cf, -sf, zero], [sf, cf, zero], [zero, zero, np.ones(n)]]
    q_can, dist, rz = _closed_form(robot, side, pos, r, yaw)
    l1, l2 = robot.thigh, robot.shank
    if robot.closed_form:
        bad = _out_of_reach(dist, rz, l1, l2)
        if np.any(bad):
            i, step, time = _first_bad(bad, steps, times)
            raise UnreachableError(
                f"{'left' if side == LEFT else 'right'} foot out of reach: hip-to-ankle distance "
                f"{dist[i]:.4f} m, the leg reaches [{abs(l1 - l2):.4f}, {l1 + l2:.4f}] m",
                step,
                time,
            )
        q = q_can * _signs(robot, side)
    else:
        rot = np.stack([np.stack(r[0], -1), np.stack(r[1], -1), np.stack(r[2], -1)], -2)
        q = _general(robot, side, pos, rot, q_can, dist, steps, times)
    if check_limits:
        _check_limits(robot, side, q, steps, times)
    return q[0] if single else q


KNEE_SEED = 0.25
"""Least knee flexion (rad) of the general IK's seed: Newton started on the flexed branch stays
there."""

HOMOTOPY_STEPS = 12
"""Targets a pose that Newton misses from its seed is approached in, from the standing pose."""


def _general(robot: Robot, side: int, pos, rot, q_can, dist, steps, times) -> np.ndarray:
    """Newton on the exact chain from the closed form of the nearest canonical leg; a pose it misses
    (or reaches with the knee bent backward) is approached again step by step from the standing
    pose (a homotopy: the same branch throughout)."""
    leg = 0 if side == LEFT else 1
    order = [LEG_JOINTS.index(role) for role in robot.roles]
    signs = _signs(robot, side)
    knee = robot.role_index("knee")
    seed = q_can[:, order] * signs
    straight = robot.knee_straight[leg]
    seed[:, knee] = straight + signs[knee] * np.maximum(q_can[:, 3], KNEE_SEED)
    chain = robot.chains[leg]
    q, residual = solve_chain_ik(chain, pos, rot, seed)

    def missed(q, residual):
        backward = signs[knee] * (q[:, knee] - straight) < -1e-9
        return ~(residual <= UNREACHED_TOL) | backward

    bad = missed(q, residual)
    if np.any(bad):
        q_ref = _reference_stance(robot, leg)
        p_ref, r_ref = chain_fk(chain, q_ref[None])
        idx = np.flatnonzero(bad)
        q_h = np.repeat(q_ref[None], len(idx), 0)
        turn = rotation_error(rot[idx], np.repeat(r_ref, len(idx), 0))  # R* R_ref^T as a vector
        for k in range(1, HOMOTOPY_STEPS + 1):
            s = k / HOMOTOPY_STEPS
            target_p = p_ref + s * (pos[idx] - p_ref)
            target_r = rotation_matrices(s * turn) @ r_ref
            q_h, res_h = solve_chain_ik(chain, target_p, target_r, q_h)
        q[idx], residual[idx] = q_h, res_h
        bad = missed(q, residual)
    if np.any(bad):
        i, step, time = _first_bad(bad, steps, times)
        raise UnreachableError(
            f"{'left' if side == LEFT else 'right'} foot out of reach: the sole misses its target by "
            f"{residual[i]:.2e} m (hip-to-ankle distance ~{dist[i]:.4f} m, the leg reaches "
            f"~{robot.leg_length:.4f} m)",
            step,
            time,
        )
    return q


def _reference_stance(robot: Robot, leg: int) -> np.ndarray:
    """(6,) a leg's standing joint angles: the robot's standing pose, else the knee flexed by
    ``2 KNEE_SEED`` with the sole level under it (solved once from the straight leg)."""
    if robot.standing_joints:
        return np.asarray(robot.standing_joints[6 * leg : 6 * leg + 6], dtype=float)
    chain = robot.chains[leg]
    signs = _signs(robot, LEFT if leg == 0 else RIGHT)
    knee = robot.role_index("knee")
    q = np.zeros(6)
    q[knee] = robot.knee_straight[leg] + signs[knee] * 2 * KNEE_SEED
    pos, _ = chain_fk(chain, q[None])
    q, _ = solve_chain_ik(chain, pos, np.eye(3)[None], q[None])
    return q[0]


def _closed_form(robot: Robot, side: int, pos, r, yaw):
    """Canonical angles (n, 6) in :data:`LEG_JOINTS` order of the closed-form leg of ``robot``'s
    scalar lengths, with the hip-to-ankle distance and its height in the sole frame (n,)."""
    origin, offset = _leg_vectors(robot, side)
    l1, l2, h = robot.thigh, robot.shank, robot.ankle_height
    n = len(pos)
    ankle = [pos[:, 0] + r[0][2] * h, pos[:, 1] + r[1][2] * h, pos[:, 2] + r[2][2] * h]
    fixed_hip = abs(offset[0]) + abs(offset[1]) == 0.0
    c, s = 1.0, 0.0  # yaw of the hip offset: irrelevant when it lies on the yaw axis
    for _ in range(30):
        if not fixed_hip:
            c, s = np.cos(yaw), np.sin(yaw)
        d0 = origin[0] + c * offset[0] - s * offset[1] - ankle[0]
        d1 = origin[1] + s * offset[0] + c * offset[1] - ankle[1]
        d2 = origin[2] + offset[2] - ankle[2]
        # A -> H in the sole frame: r = R_foot^T (H - A)
        rx = r[0][0] * d0 + r[1][0] * d1 + r[2][0] * d2
        ry = r[0][1] * d0 + r[1][1] * d1 + r[2][1] * d2
        rz = r[0][2] * d0 + r[1][2] * d1 + r[2][2] * d2
        uz = np.sqrt(ry * ry + rz * rz)  # the leg-plane vector u = Rx(q6) r = (rx, 0, uz)
        q6 = np.arctan2(ry, rz)
        c6, s6 = rz / uz, ry / uz
        th1, th2, cb, sb = _planar_parts(rx, uz, l1, l2)
        q5 = -th1
        q4 = th1 - th2
        # R_thigh = R_foot Rx(-q6) Ry(th2) (th2 = -(q4 + q5)): only the entries giving q1, q2, q3.
        w1 = r[2][1] * c6 - r[2][2] * s6
        w2 = r[2][1] * s6 + r[2][2] * c6
        t20 = r[2][0] * cb - w2 * sb
        t22 = r[2][0] * sb + w2 * cb
        t01 = r[0][1] * c6 - r[0][2] * s6
        t11 = r[1][1] * c6 - r[1][2] * s6
        q2 = np.arcsin(_clip1(w1))
        q3 = np.arctan2(-t20, t22)
        q1 = np.arctan2(-t01, t11)
        if fixed_hip:  # H does not depend on the yaw: one pass is exact
            break
        change = np.max(np.abs((q1 - yaw + np.pi) % (2 * np.pi) - np.pi)) if n else 0.0
        yaw = q1
        if change < 1e-15:
            break
    dist = np.sqrt(rx * rx + ry * ry + rz * rz)
    return np.stack([q1, q2, q3, q4, q5, q6], -1), dist, rz


def _check_limits(robot: Robot, side: int, q: np.ndarray, steps, times) -> None:
    sl = slice(0, 6) if side == LEFT else slice(6, 12)
    lower = np.asarray(robot.joint_lower[sl]) - 1e-9
    upper = np.asarray(robot.joint_upper[sl]) + 1e-9
    bad = (q < lower) | (q > upper)
    if np.any(bad):
        rows = np.any(bad, axis=1)
        i, step, time = _first_bad(rows, steps, times)
        j = int(np.flatnonzero(bad[i])[0])
        name = robot.joint_names[sl][j]
        raise UnreachableError(
            f"joint {name} = {q[i, j]:.3f} rad is outside its limits [{lower[j] + 1e-9:.3f}, "
            f"{upper[j] - 1e-9:.3f}] rad",
            step,
            time,
        )


def leg_points(robot: Robot, side: int, q) -> np.ndarray:
    """Points of one leg for given joint angles, for drawing it.

    Parameters
    ----------
    robot : Robot
        The robot.
    side : int
        +1 left, -1 right.
    q : array_like
        (n, 6) or (6,) joint angles in the robot's convention, rad.

    Returns
    -------
    numpy.ndarray
        (n, 5, 3) yaw-axis point, hip, knee, ankle and sole in the pelvis frame, m.
    """
    pts, _ = _forward(robot, side, q)
    return pts


def leg_fk(robot: Robot, side: int, q) -> tuple[np.ndarray, np.ndarray]:
    """Forward kinematics: the sole pose for joint angles ``q`` (robot's convention).

    Parameters
    ----------
    robot : Robot
    side : int
        +1 left, -1 right.
    q : array_like
        (n, 6) or (6,) joint angles, rad.

    Returns
    -------
    position, rotation : numpy.ndarray
        Sole point (n, 3) or (3,) in the pelvis frame (m) and sole orientation (n, 3, 3) or (3, 3).
    """
    pts, rot = _forward(robot, side, q)
    single = np.asarray(q).ndim == 1
    return (pts[0, 4], rot[0]) if single else (pts[:, 4], rot)


def _forward(robot: Robot, side: int, q) -> tuple[np.ndarray, np.ndarray]:
    if not robot.closed_form:
        return _forward_chain(robot, side, q)
    q = np.asarray(q, dtype=float).reshape(-1, 6) * _signs(robot, side)
    origin, offset = _leg_vectors(robot, side)
    q1, q2, q3, q4, q5, q6 = q.T
    yaw = rot_z(q1)
    hip = origin + yaw @ offset
    r_thigh = yaw @ rot_x(q2) @ rot_y(q3)
    knee = hip - r_thigh[:, :, 2] * robot.thigh
    r_shank = r_thigh @ rot_y(q4)
    ankle = knee - r_shank[:, :, 2] * robot.shank
    r_foot = r_shank @ rot_y(q5) @ rot_x(q6)
    sole = ankle - r_foot[:, :, 2] * robot.ankle_height
    base = np.broadcast_to(origin, hip.shape)
    return np.stack([base, hip, knee, ankle, sole], axis=1), r_foot


def _forward_chain(robot: Robot, side: int, q) -> tuple[np.ndarray, np.ndarray]:
    """Points (first joint, hip centre, knee, ankle centre, sole) and sole rotation of the exact
    chain; each point moves with the link it belongs to."""
    chain = robot.chains[0 if side == LEFT else 1]
    rots, trans = chain_transforms(chain, q)
    mirror = np.array([1.0, float(side), 1.0])
    origin = np.asarray(robot.hip_yaw_origin) * mirror
    hip = origin + np.asarray(robot.hip_offset) * mirror
    anchors = chain.anchor_array
    knee = anchors[robot.role_index("knee")]
    sole = np.asarray(chain.sole)
    ankle = sole + chain.sole_matrix[:, 2] * robot.ankle_height
    points = [(origin, 0), (hip, 3), (knee, 4), (ankle, 6), (sole, 6)]
    pts = np.stack([np.einsum("nij,j->ni", rots[:, k], p) + trans[:, k] for p, k in points], 1)
    return pts, rots[:, 6] @ chain.sole_matrix


def pelvis_position(robot: Robot, com, pelvis_yaw) -> np.ndarray:
    """Pelvis origin for a CoM and a level pelvis: ``com - Rz(yaw) com_offset``.

    Parameters
    ----------
    robot : Robot
        Gives ``com_offset``, the CoM in the pelvis frame, m.
    com : array_like
        (n, 3) CoM, world frame, m.
    pelvis_yaw : array_like
        (n,) pelvis yaw, rad.

    Returns
    -------
    numpy.ndarray
        (n, 3) pelvis origin, world frame, m.
    """
    com = np.asarray(com, dtype=float)
    yaw = np.asarray(pelvis_yaw, dtype=float)
    off = np.asarray(robot.com_offset)
    c, s = np.cos(yaw), np.sin(yaw)
    return com - np.stack(
        [c * off[0] - s * off[1], s * off[0] + c * off[1], np.full_like(yaw, off[2])], -1
    )


def walk_ik(
    robot: Robot, pelvis_pos, pelvis_yaw, left_foot, right_foot, *, steps=None, times=None
) -> np.ndarray:
    """Both legs' joint angles (n, 12) for a level pelvis and level soles given in the world frame.

    Parameters
    ----------
    pelvis_pos : array_like
        (n, 3) pelvis origin, m.
    pelvis_yaw : array_like
        (n,) pelvis yaw, rad.
    left_foot, right_foot : array_like
        (n, 4) sole poses (x, y, z, yaw), m and rad.
    steps, times : array_like, optional
        For error messages (see :func:`solve_leg_ik`).

    Returns
    -------
    numpy.ndarray
        (n, 12) joint angles in :attr:`Robot.joint_names` order and the robot's convention, rad.
    """
    pelvis_pos = np.asarray(pelvis_pos, dtype=float)
    yaw = np.asarray(pelvis_yaw, dtype=float)
    c, s = np.cos(yaw), np.sin(yaw)
    out = np.empty((len(yaw), 12))
    for side, foot, cols in ((LEFT, left_foot, slice(0, 6)), (RIGHT, right_foot, slice(6, 12))):
        foot = np.asarray(foot, dtype=float)
        d = foot[:, :3] - pelvis_pos
        local = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]], -1)
        out[:, cols] = solve_leg_ik(
            robot, side, local, foot_yaw=foot[:, 3] - yaw, steps=steps, times=times
        )
    return out
