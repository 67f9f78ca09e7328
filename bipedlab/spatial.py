"""Planar and spatial rotations the walking code shares: angle wrapping, yaw rotations, attitude.

Conventions: world x forward, y left, z up; yaw counter-clockwise seen from above; a rotation matrix
row-major as MuJoCo stores it (``xmat``: 9 numbers); roll, pitch, yaw the intrinsic z-y-x angles
(``R = Rz(yaw) Ry(pitch) Rx(roll)``). Scalar functions use :mod:`math` on purpose: they run every
control tick, where a numpy call on a 3-vector costs more than the arithmetic.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "mean_yaw",
    "rectangles_apart",
    "rot2",
    "rpy",
    "tilt",
    "wrap",
    "yaw_of",
    "yaw_quaternions",
]

_TWO_PI = 2.0 * math.pi


def wrap(angle):
    """``angle`` minus the nearest multiple of 2 pi: in [-pi, pi], rad (a float, or an array of the
    shape of ``angle``)."""
    if isinstance(angle, (float, int)):
        return math.remainder(angle, _TWO_PI)
    a = np.asarray(angle, dtype=float)
    return a - _TWO_PI * np.round(a / _TWO_PI)


def mean_yaw(a: float, b: float) -> float:
    """The heading half way from ``a`` to ``b`` along the shorter arc, rad."""
    return a + 0.5 * math.remainder(b - a, _TWO_PI)


def rot2(yaw) -> np.ndarray:
    """Rotation by ``yaw`` (counter-clockwise), rad: (2, 2), or (..., 2, 2) for an array of yaws."""
    if isinstance(yaw, (float, int)):
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([[c, -s], [s, c]])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def rpy(xmat) -> tuple[float, float, float]:
    """Roll, pitch, yaw (intrinsic z-y-x) of a row-major rotation matrix (9,), rad."""
    return (
        math.atan2(xmat[7], xmat[8]),
        math.asin(max(-1.0, min(1.0, -xmat[6]))),
        math.atan2(xmat[3], xmat[0]),
    )


def yaw_of(xmat) -> float:
    """Heading of a body's x axis (row-major rotation matrix (9,)) seen from above, rad."""
    return math.atan2(xmat[3], xmat[0])


def tilt(roll, pitch):
    """Angle between a body's z axis and the vertical from its roll and pitch, rad (arrays work)."""
    return np.arccos(np.clip(np.cos(roll) * np.cos(pitch), -1.0, 1.0))


def yaw_quaternions(yaw) -> np.ndarray:
    """(n, 4) unit quaternions (w, x, y, z: MuJoCo's order) of rotations by ``yaw`` (n,) about z."""
    half = 0.5 * np.asarray(yaw, dtype=float)
    zero = np.zeros_like(half)
    return np.column_stack([np.cos(half), zero, zero, np.sin(half)])


def rectangles_apart(a, b, direction: float, margin: float = 0.0) -> float:
    """How far to move rectangle ``b`` along the heading ``direction`` (rad) so that it is
    ``margin`` clear of rectangle ``a``: 0 when it already is, m.

    A rectangle is ``(x, y, yaw, half_length, half_width)``: its centre, its heading and its half
    extents along and across it (a sole seen from above). By the separating-axis theorem two
    rectangles are apart when their projections on one of the four edge normals are; moving ``b``
    by ``d`` along ``n`` shifts its projection on an axis ``k`` by ``d (n . k)``, so each axis gives
    the ``d >= 0`` that separates along it (none when ``n . k = 0``), and the smallest is the
    answer (``inf`` when no move along ``n`` separates them).
    """
    nx, ny = math.cos(direction), math.sin(direction)
    cx, cy = b[0] - a[0], b[1] - a[1]
    frames = []
    for x, y, yaw, hl, hw in (a, b):
        c, s = math.cos(yaw), math.sin(yaw)
        frames.append(((c, s), (-s, c), hl, hw))
    best = math.inf
    for axis in (frames[0][0], frames[0][1], frames[1][0], frames[1][1]):
        kx, ky = axis
        # both rectangles' half extents projected on the axis, and the margin
        reach = margin
        for (ux, uy), (vx, vy), hl, hw in frames:
            reach += hl * abs(ux * kx + uy * ky) + hw * abs(vx * kx + vy * ky)
        gap = cx * kx + cy * ky
        if abs(gap) >= reach:
            return 0.0
        along = nx * kx + ny * ky
        if along > 1e-12:
            best = min(best, (reach - gap) / along)
        elif along < -1e-12:
            best = min(best, (-reach - gap) / along)
    return best
