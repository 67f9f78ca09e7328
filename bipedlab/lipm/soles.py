"""What of a foot touches the floor, and its sole, from a compiled MuJoCo model.

**Contact geoms.** A foot's geoms are those of its body and of the bodies welded to it (children
without joints). Of these, the ones that can touch the floor are those MuJoCo would collide with a
floor plane: by the collision bitmasks (``contype`` of one against ``conaffinity`` of the other,
either way round), **or** named with the floor in an explicit ``<pair>`` (the MJX convention, every
geom ``contype="0" conaffinity="0"``; the pair's friction, ``condim`` and ``solref`` then govern the
contact, and they are part of the compiled model that is simulated). The floor is the model's plane
geoms in the world body; a model without one (a bare robot, a URDF) has the geoms with a non-zero
bitmask (or, failing those, those named in any ``<pair>``) as its contact geoms.

**The sole frame.** The sole is the plane a foot rests flat on: of the supporting planes of the
convex hull of its contact geoms (box corners, mesh vertices, the rims of a standing cylinder's
discs; the centres of spheres and the axes of capsules and lying cylinders, whose radius offsets the
plane), the one whose normal is nearest the
pelvis' down direction at the zero pose (:func:`sole_rotation`); when the geoms are coplanar (the
G1's four spheres), their plane; when collinear (one capsule), the plane through the line nearest
level. Most models have level soles at the zero pose; the Berkeley Humanoid's are pitched 10 deg.
The sole frame has its z axis up along that plane's normal and its x axis along the pelvis' x
projected onto the plane.

**The sole.** Each contact geom contributes the points where it can touch a plane below it, from
its compiled size: a box its 8 corners; a sphere its lowest point; a capsule the lowest points of
its two end spheres; a cylinder the lowest points of its two end discs (a level disc: the four
extremes of its bounding square); an ellipsoid its lowest point; a mesh its compiled vertices; any
other type the corners of MuJoCo's bounding box (``geom_aabb``). The sole plane is the lowest of
these points (in the sole frame at the zero pose), and the sole is the bounding
rectangle, seen from below, of the points within :data:`SOLE_TOLERANCE` of that plane: the
rectangle the support polygon spans. A box sole gives its bottom face; a foot of four spheres the
rectangle of their contact points; one capsule along the foot a line (zero width), as it is.
"""

from __future__ import annotations

import numpy as np

SOLE_TOLERANCE = 0.002
"""Points of the contact geoms less than this above the lowest one are on the sole, m."""


def floor_geoms(mujoco, model) -> list[int]:
    """The plane geoms of the world body (the floor), in model order.

    Parameters
    ----------
    mujoco : module
    model : mujoco.MjModel

    Returns
    -------
    list of int
        Geom ids; empty for a bare robot.
    """
    return [
        g
        for g in range(model.ngeom)
        if model.geom_bodyid[g] == 0 and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE
    ]


def welded_bodies(mujoco, model, body: int) -> list[int]:
    """``body`` and its descendants rigidly attached to it (no joint in between).

    Parameters
    ----------
    mujoco : module
    model : mujoco.MjModel
    body : int

    Returns
    -------
    list of int
        Body ids, ``body`` first.
    """
    out = [body]
    for b in range(body + 1, model.nbody):  # MuJoCo numbers bodies depth first
        if int(model.body_parentid[b]) in out and model.body_jntnum[b] == 0:
            out.append(b)
    return out


def _bitmask_contact(model, g: int, f: int) -> bool:
    return bool(
        (model.geom_contype[g] & model.geom_conaffinity[f])
        or (model.geom_contype[f] & model.geom_conaffinity[g])
    )


def contact_geoms(mujoco, model, body: int) -> tuple[int, ...]:
    """The geoms of foot ``body`` (and bodies welded to it) that can touch the floor.

    See the module docstring for the rule.

    Parameters
    ----------
    mujoco : module
    model : mujoco.MjModel
    body : int
        The foot body.

    Returns
    -------
    tuple of int
        Geom ids in model order; empty when none can.
    """
    bodies = set(welded_bodies(mujoco, model, body))
    mine = [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in bodies]
    floors = floor_geoms(mujoco, model)
    paired = {(int(model.pair_geom1[p]), int(model.pair_geom2[p])) for p in range(model.npair)}
    paired |= {(b, a) for a, b in paired}
    if floors:
        return tuple(
            g
            for g in mine
            if any(_bitmask_contact(model, g, f) or (g, f) in paired for f in floors)
        )
    flagged = tuple(g for g in mine if model.geom_contype[g] or model.geom_conaffinity[g])
    return flagged or tuple(g for g in mine if any(a == g for a, _ in paired))


def _disc_points(centre, normal, radius) -> np.ndarray:
    """Lowest points of a disc: the extremes of its bounding square when it is level, else the one
    lowest point of its rim."""
    n = normal / np.linalg.norm(normal)
    down = np.array([0.0, 0.0, -1.0])
    tangent = down - n * (n @ down)
    norm = np.linalg.norm(tangent)
    if norm < 1e-9:
        ex, ey = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
        return np.array(
            [centre + radius * ex, centre - radius * ex, centre + radius * ey, centre - radius * ey]
        )
    return (centre + radius * tangent / norm)[None]


def support_points(mujoco, model, data, g: int, rot=np.eye(3), origin=np.zeros(3)) -> np.ndarray:
    """Points of geom ``g`` that can rest on a plane below it (see the module docstring).

    Parameters
    ----------
    mujoco : module
    model : mujoco.MjModel
    data : mujoco.MjData
        After forward kinematics.
    g : int
        The geom.
    rot, origin : numpy.ndarray
        The frame the points are expressed in ((3, 3) orientation and (3,) origin in the world):
        "below" is its -z.

    Returns
    -------
    numpy.ndarray
        (k, 3) points in that frame, m.
    """
    types = mujoco.mjtGeom
    r = rot.T @ data.geom_xmat[g].reshape(3, 3)  # geom axes in the frame
    c = rot.T @ (data.geom_xpos[g] - origin)
    size = model.geom_size[g]
    kind = model.geom_type[g]
    down = np.array([0.0, 0.0, -1.0])
    if kind == types.mjGEOM_BOX:
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return c + (signs * size) @ r.T
    if kind == types.mjGEOM_SPHERE:
        return (c + size[0] * down)[None]
    if kind == types.mjGEOM_CAPSULE:
        axis = r[:, 2] * size[1]
        return np.array([c + axis, c - axis]) + size[0] * down
    if kind == types.mjGEOM_CYLINDER:
        axis = r[:, 2] * size[1]
        return np.concatenate(
            [_disc_points(c + axis, r[:, 2], size[0]), _disc_points(c - axis, r[:, 2], size[0])]
        )
    if kind == types.mjGEOM_ELLIPSOID:
        # x = c + R diag(s) u, |u| = 1: the lowest point has u along -diag(s) R^T z.
        u = -size * (r.T @ np.array([0.0, 0.0, 1.0]))
        return (c + r @ (size * u / np.linalg.norm(u)))[None]
    if kind == types.mjGEOM_MESH and model.geom_dataid[g] >= 0:
        mesh = model.geom_dataid[g]
        start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        return c + model.mesh_vert[start : start + count].astype(float) @ r.T
    centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return c + (centre + signs * half) @ r.T


def _core_points(mujoco, model, data, g: int) -> np.ndarray:
    """Points whose convex hull, offset by the geom's rounding radius, is the geom (world frame)."""
    types = mujoco.mjtGeom
    r = data.geom_xmat[g].reshape(3, 3)
    c = data.geom_xpos[g]
    size = model.geom_size[g]
    kind = model.geom_type[g]
    if kind == types.mjGEOM_SPHERE or kind == types.mjGEOM_ELLIPSOID:
        return c[None]
    if kind == types.mjGEOM_CAPSULE:
        return np.array([c + r[:, 2] * size[1], c - r[:, 2] * size[1]])
    if kind == types.mjGEOM_CYLINDER and abs(r[2, 2]) < np.sqrt(0.5):  # lying: rests on its side
        return np.array([c + r[:, 2] * size[1], c - r[:, 2] * size[1]])
    if kind == types.mjGEOM_CYLINDER:  # standing: rests on an end disc
        angle = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
        rim = size[0] * (np.outer(np.cos(angle), r[:, 0]) + np.outer(np.sin(angle), r[:, 1]))
        return np.concatenate([c + r[:, 2] * size[1] + rim, c - r[:, 2] * size[1] + rim])
    return support_points(mujoco, model, data, g)


MAX_SOLE_TILT = np.radians(45.0)
"""A sole tilted more than this at the zero pose (rad) is refused: the foot has no sole below it."""


def sole_rotation(mujoco, model, data, geoms, rot: np.ndarray) -> np.ndarray:
    """The sole frame of a foot at the zero pose (module docstring).

    Parameters
    ----------
    mujoco : module
    model : mujoco.MjModel
    data : mujoco.MjData
        At the zero pose, after forward kinematics.
    geoms : sequence of int
        The foot's contact geoms.
    rot : numpy.ndarray
        (3, 3) the pelvis orientation in the world.

    Returns
    -------
    numpy.ndarray
        (3, 3) the sole frame's axes (columns x, y, z) in the pelvis frame; exactly the identity
        when the sole is level to 1e-9 rad.

    Raises
    ------
    ValueError
        When the sole is tilted more than :data:`MAX_SOLE_TILT`.
    """
    points = np.concatenate([_core_points(mujoco, model, data, g) for g in geoms]) @ rot
    down = np.array([0.0, 0.0, -1.0])
    centred = points - points.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    scale = max(float(sv[0]), 1e-12) if len(sv) else 1e-12
    rank = int(np.sum(sv > 1e-9 * scale)) if sv[0] > 1e-12 else 0
    if rank >= 3:
        from scipy.spatial import ConvexHull

        normals = ConvexHull(points).equations[:, :3]
        normal = normals[int(np.argmax(normals @ down))]
    elif rank == 2:
        normal = vt[2]
    elif rank == 1:
        line = vt[0]
        normal = down - line * (line @ down)
    else:
        normal = down
    norm = np.linalg.norm(normal)
    normal = down if norm < 1e-9 else normal / norm
    if normal @ down < 0:
        normal = -normal
    tilt = float(np.arccos(np.clip(normal @ down, -1.0, 1.0)))
    if tilt < 1e-9:
        return np.eye(3)
    if tilt > MAX_SOLE_TILT:
        raise ValueError(f"the sole is tilted {np.degrees(tilt):.0f} deg at the zero pose")
    z = -normal
    x = np.array([1.0, 0.0, 0.0]) - z * z[0]
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def sole_rectangle(points: np.ndarray) -> tuple[tuple[float, float, float, float], float]:
    """The sole of a foot from its contact geoms' support points (module docstring).

    Parameters
    ----------
    points : numpy.ndarray
        (k, 3) support points in a frame whose -z is down, m.

    Returns
    -------
    rect : tuple of float
        x_min, x_max, y_min, y_max of the points within :data:`SOLE_TOLERANCE` of the lowest, m.
    z : float
        The sole plane: the lowest point's z, m.
    """
    z = float(points[:, 2].min())
    low = points[points[:, 2] <= z + SOLE_TOLERANCE]
    return (
        float(low[:, 0].min()),
        float(low[:, 0].max()),
        float(low[:, 1].min()),
        float(low[:, 1].max()),
    ), z


__all__ = [
    "SOLE_TOLERANCE",
    "contact_geoms",
    "floor_geoms",
    "MAX_SOLE_TILT",
    "sole_rectangle",
    "sole_rotation",
    "support_points",
    "welded_bodies",
]
