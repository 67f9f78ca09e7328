"""Measured-vs-planned figures of a MuJoCo walk, and the numbers they show."""

import dataclasses

import numpy as np
import pytest

from bipedlab.lipm.pattern import plan_walk
from bipedlab.lipm.robots import get_robot
from bipedlab.viz.sim_plots import (
    cop_inside,
    placement_errors,
    support_polygons,
    walk_figures,
)


@pytest.fixture(scope="module")
def walk():
    pytest.importorskip("mujoco", reason="the sim extra (mujoco) is not installed")
    from bipedlab.sim import simulate_walk

    pattern = plan_walk("af10", distance=0.4)
    return pattern, simulate_walk(pattern, settle_time=0.3, hold_time=0.3)


def test_four_figures_are_written(walk, tmp_path):
    pattern, report = walk
    paths = walk_figures(report, pattern, tmp_path / "figs")
    assert [p.name for p in paths] == [
        "af10_sim_com_capture.png",
        "af10_sim_cop_zmp.png",
        "af10_sim_foot_placement.png",
        "af10_sim_joints.png",
    ]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 20_000
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == sorted(p.name for p in paths)


def test_the_measured_capture_point_is_the_dcm_of_the_measured_com_velocity(walk):
    """The figure's capture point: the trace's CoM velocity (MuJoCo's subtree velocity) agrees with
    the central difference of its CoM, so xi = c + c' / omega is the DCM of the measured motion."""
    _, report = walk
    tr = report.trace
    diff = np.gradient(tr.com[:, :2], tr.time, axis=0)
    inner = slice(5, -5)
    scale = np.max(np.abs(tr.com_velocity[inner, :2]))
    assert np.max(np.abs(diff[inner] - tr.com_velocity[inner, :2])) < 0.05 * scale


def test_inside_the_support_polygon_with_its_tolerance():
    square = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.05], [0.0, 0.05]])
    assert cop_inside(np.array([0.05, 0.02]), square)
    assert cop_inside(np.array([0.101, 0.02]), square)  # 1 mm out: within the 2 mm tolerance
    assert not cop_inside(np.array([0.104, 0.02]), square)
    assert not cop_inside(np.array([0.05, -0.01]), square)


def test_measured_cop_lies_in_the_measured_support_polygon(walk):
    _pattern, report = walk
    rows, polygons = support_polygons(report, get_robot("af10"))
    tr = report.trace
    inside = [
        cop_inside(tr.cop[k], poly)
        for k, poly in zip(rows, polygons)
        if poly is not None and np.all(np.isfinite(tr.cop[k]))
    ]
    assert len(inside) > 100 and np.mean(inside) > 0.99  # a CoP is inside its support, physically


def test_placement_error_of_shifted_feet_is_the_shift(walk):
    pattern, report = walk
    base = placement_errors(report, pattern)
    shift = np.array([0.013, -0.004, 0.0])
    moved = dataclasses.replace(
        report, trace=dataclasses.replace(report.trace, feet=report.trace.feet + shift)
    )
    err = placement_errors(moved, pattern)
    # Straight walk: the planned heading is 0, so along = +x and across = +y.
    np.testing.assert_allclose(
        err[:, 2:] - base[:, 2:], np.tile(shift[:2], (len(err), 1)), atol=1e-12
    )
    assert np.all(np.abs(base[:, 2:]) < 0.03)  # the unshifted walk lands within 3 cm
