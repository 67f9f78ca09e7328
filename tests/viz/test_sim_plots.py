"""Measured-vs-planned figures of a MuJoCo walk, and the numbers they show."""

import dataclasses
import math

import numpy as np
import pytest

from bipedlab.lipm.pattern import plan_walk
from bipedlab.lipm.pendulum import GRAVITY
from bipedlab.lipm.robots import get_robot
from bipedlab.viz.sim_plots import (
    capture_points,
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


def test_capture_point_of_a_sampled_sine_matches_the_closed_form():
    z = 0.3
    omega = math.sqrt(GRAVITY / z)
    t = np.arange(0, 2, 0.004)
    com = np.column_stack([0.02 * np.sin(3 * t), 0.01 * np.cos(2 * t), np.full_like(t, z)])
    exact = np.column_stack(
        [
            0.02 * np.sin(3 * t) + 0.06 * np.cos(3 * t) / omega,
            0.01 * np.cos(2 * t) - 0.02 * np.sin(2 * t) / omega,
        ]
    )
    # central differences: error ~ (dt^2 / 6) * |c'''| / omega, ~1e-7 m here
    assert np.max(np.abs(capture_points(t, com, z)[1:-1] - exact[1:-1])) < 1e-6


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
