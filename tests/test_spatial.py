"""The shared geometry: angle wrapping, headings, attitude, and the soles' separation."""

import math

import numpy as np
import pytest
from matplotlib.path import Path

from bipedlab.spatial import mean_yaw, rectangles_apart, rot2, rpy, tilt, wrap, yaw_of


def test_wrap_lands_in_range_and_keeps_the_angle():
    angles = np.linspace(-20, 20, 401)
    w = wrap(angles)
    assert np.all(np.abs(w) <= math.pi + 1e-12)
    assert np.allclose(np.cos(w), np.cos(angles)) and np.allclose(np.sin(w), np.sin(angles))
    assert wrap(3 * math.pi / 2) == pytest.approx(-math.pi / 2)


def test_mean_yaw_takes_the_shorter_arc():
    assert mean_yaw(3.0, -3.0) == pytest.approx(math.pi, abs=1e-12) or mean_yaw(
        3.0, -3.0
    ) == pytest.approx(-math.pi, abs=1e-12)
    assert mean_yaw(0.2, 0.6) == pytest.approx(0.4)


def test_rpy_inverts_the_zyx_product():
    yaw, pitch, roll = 0.7, -0.3, 0.2
    cz, sz, cp, sp, cr, sr = (f(a) for a in (yaw, pitch, roll) for f in (math.cos, math.sin))
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    xmat = (Rz @ Ry @ Rx).ravel()
    assert rpy(xmat) == pytest.approx((roll, pitch, yaw))
    assert yaw_of(xmat) == pytest.approx(yaw)
    assert tilt(roll, pitch) == pytest.approx(math.acos((Rz @ Ry @ Rx)[2, 2]))
    assert rot2(yaw) @ np.array([1.0, 0.0]) == pytest.approx([cz, sz])


def _corners(rect):
    x, y, yaw, hl, hw = rect
    return np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]]) @ rot2(yaw).T + [x, y]


def _distance(a, b):
    """Euclidean distance between two rectangles (0 when they overlap): dense boundary points,
    and matplotlib's point-in-polygon for overlap; independent of the separating axes."""
    ca, cb = _corners(a), _corners(b)
    if Path(ca).contains_points(cb).any() or Path(cb).contains_points(ca).any():
        return 0.0
    t = np.linspace(0.0, 1.0, 150)[:, None]
    pts = lambda c: np.concatenate([c[i] + t * (c[(i + 1) % 4] - c[i]) for i in range(4)])  # noqa: E731
    pa, pb = pts(ca), pts(cb)
    return float(np.sqrt(((pa[:, None, :] - pb[None, :, :]) ** 2).sum(-1)).min())


@pytest.mark.parametrize("seed", range(20))
def test_rectangles_apart_is_the_smallest_separating_move(seed):
    rng = np.random.default_rng(seed)
    a = (0.0, 0.0, rng.uniform(-0.5, 0.5), rng.uniform(0.04, 0.12), rng.uniform(0.02, 0.06))
    b = (
        *rng.uniform(-0.1, 0.1, 2),
        rng.uniform(-1.5, 1.5),
        rng.uniform(0.04, 0.12),
        rng.uniform(0.02, 0.06),
    )
    heading = rng.uniform(-math.pi, math.pi)
    moved = lambda s: (b[0] + s * math.cos(heading), b[1] + s * math.sin(heading), *b[2:])  # noqa: E731
    touching = rectangles_apart(a, b, heading)
    assert touching >= 0 and math.isfinite(touching)
    # without a margin the separating axes are exact: just short of the move they overlap, just
    # past it they do not
    if touching > 1e-3:
        assert _distance(a, moved(touching - 1e-3)) == 0.0
    assert _distance(a, moved(touching + 1e-3)) > 0.0
    # with a margin: at least that far apart, after a longer move
    d = rectangles_apart(a, b, heading, 0.01)
    assert _distance(a, moved(d)) >= 0.01 - 2e-4
    assert d >= touching


def test_rectangles_apart_is_zero_for_apart_soles_and_infinite_along_a_useless_line():
    sole = (0.0, 0.0, 0.0, 0.1, 0.04)
    assert rectangles_apart(sole, (0.0, 0.2, 0.0, 0.1, 0.04), math.pi / 2, 0.01) == 0.0
    assert rectangles_apart(sole, (0.0, 0.05, 0.0, 0.1, 0.04), math.pi / 2, 0.01) == pytest.approx(
        0.04
    )
    # moving along x from straight above (y = 0.0) can separate only along x
    assert rectangles_apart(sole, (0.0, 0.0, 0.0, 0.1, 0.04), 0.0, 0.0) == pytest.approx(0.2)
