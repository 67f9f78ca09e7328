"""Measured against planned, for a MuJoCo walk: four figures (PNG), :func:`walk_figures`.

* ``*_com_capture.png`` — CoM and capture point, measured and planned, x and y against time, and the
  distance between measured and planned. The capture point is the DCM xi = c + c_dot / omega
  (:func:`bipedlab.lipm.dcm.dcm`) with omega = sqrt(g / z_c) (the LIPM's, z_c the planned CoM
  height) and the measured CoM velocity.
* ``*_cop_zmp.png`` — the measured centre of pressure against the planned ZMP: seen from above over
  the planned soles, and x, y against time inside the band of the measured support polygon (the
  convex hull of the soles carrying more than :data:`LOADED_SHARE` of the weight, placed at the
  measured ankles and headings). The title gives the share of loaded samples whose CoP lies inside
  that polygon (within :data:`INSIDE_TOLERANCE`).
* ``*_foot_placement.png`` — each planned footprint and where that foot actually stood (the measured
  ankle at the middle of the planned time the foot rests on that footprint), and the placement error
  along and across the planned heading per footprint.
* ``*_joints.png`` — per leg joint, measured minus planned angle, and the servo torque against its
  limit.

Everything renders off-screen (Agg) and is written atomically (a temporary file, then
``os.replace``).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon
from matplotlib.path import Path as PolygonPath
from scipy.spatial import ConvexHull

from bipedlab._io import save_figure
from bipedlab.lipm.dcm import dcm, natural_frequency
from bipedlab.lipm.footsteps import sole_rectangles
from bipedlab.lipm.pattern import WalkPattern
from bipedlab.lipm.robots import Robot, get_robot

LOADED_SHARE = 0.05
"""A sole belongs to the support polygon when it carries more than this share of the weight."""

INSIDE_TOLERANCE = 0.002
"""Distance outside the support polygon within which a CoP still counts as inside, m."""

PLAN_STYLE = {"ls": "--", "lw": 1.4}
LEFT_COLOR, RIGHT_COLOR = "tab:blue", "tab:red"
COM_COLOR, CP_COLOR, ZMP_COLOR, COP_COLOR = "k", "tab:purple", "tab:orange", "tab:green"


def walk_figures(
    report, pattern: WalkPattern, out_dir: str | os.PathLike, robot: Robot | str | None = None
) -> list[Path]:
    """Write the four measured-vs-planned figures of a MuJoCo walk into ``out_dir``.

    Parameters
    ----------
    report : bipedlab.sim.metrics.WalkReport
        From :func:`bipedlab.sim.simulate_walk` (a walk that fell is plotted up to the fall).
    pattern : WalkPattern
        The pattern that was walked.
    out_dir : path-like
        Folder for the PNG files (created if missing).
    robot : Robot or str, optional
        For the sole rectangles (default: the pattern's robot).

    Returns
    -------
    list[pathlib.Path]
        CoM/capture point, CoP/ZMP, foot placement, joints, in that order.
    """
    robot = get_robot(robot or pattern.robot)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"{report.robot}_sim"
    return [
        plot_com_capture(report, pattern, out / f"{stem}_com_capture.png"),
        plot_cop_zmp(report, pattern, robot, out / f"{stem}_cop_zmp.png"),
        plot_foot_placement(report, pattern, robot, out / f"{stem}_foot_placement.png"),
        plot_joint_tracking(report, pattern, out / f"{stem}_joints.png"),
    ]


def _subtitle(report) -> str:
    state = f"fell at {report.fall_time:.2f} s ({report.fall_reason})" if report.fell else "walked"
    fb = "with feedback" if report.feedback else "open loop"
    return f"{report.robot} in MuJoCo, {fb}: {state}"


def _mark_fall(axes, report) -> None:
    if report.fell:
        for ax in axes:
            ax.axvline(report.fall_time, color="0.3", lw=1, ls=":", label="fall")


def plot_com_capture(report, pattern: WalkPattern, path: str | os.PathLike) -> Path:
    """CoM and capture point, measured and planned, against time (see the module docstring).

    Panels: x and y (m) of each, then the distances ``|measured - planned|`` (mm); the title gives
    their RMS while walking. A fall is marked by a dotted line.

    Parameters
    ----------
    report : bipedlab.sim.metrics.WalkReport
        The measured walk (from :func:`bipedlab.sim.simulate_walk`).
    pattern : WalkPattern
        The pattern that was walked.
    path : path-like
        The PNG file, written atomically.

    Returns
    -------
    Path
        ``path``.
    """
    tr = report.trace
    omega = natural_frequency(pattern.com_height)
    cp = dcm(tr.com[:, :2], tr.com_velocity[:, :2], omega)
    plan_cp = dcm(pattern.com[:, :2], pattern.com_velocity[:, :2], omega)
    plan_at = np.column_stack([np.interp(tr.time, pattern.time, plan_cp[:, i]) for i in (0, 1)])
    plan_com_at = tr.com_reference[:, :2]
    com_err = np.linalg.norm(tr.com[:, :2] - plan_com_at, axis=1) * 1000
    cp_err = np.linalg.norm(cp - plan_at, axis=1) * 1000
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True, constrained_layout=True)
    for ax, i, name in ((axes[0], 0, "x (forward)"), (axes[1], 1, "y (left)")):
        ax.plot(pattern.time, pattern.com[:, i], color=COM_COLOR, **PLAN_STYLE, label="CoM planned")
        ax.plot(tr.time, tr.com[:, i], color=COM_COLOR, lw=1.2, label="CoM measured")
        ax.plot(
            pattern.time, plan_cp[:, i], color=CP_COLOR, **PLAN_STYLE, label="capture point planned"
        )
        ax.plot(
            tr.time, cp[:, i], color=CP_COLOR, lw=1.0, alpha=0.8, label="capture point measured"
        )
        ax.set_ylabel(f"{name} [m]")
        ax.grid(True, alpha=0.3)
    axes[2].plot(tr.time, com_err, color=COM_COLOR, lw=1.2, label="CoM")
    axes[2].plot(tr.time, cp_err, color=CP_COLOR, lw=1.0, label="capture point")
    axes[2].set_ylabel("|measured - planned| [mm]")
    axes[2].set_xlabel("walk time [s]")
    axes[2].grid(True, alpha=0.3)
    _mark_fall(axes, report)
    axes[0].legend(loc="upper left", fontsize=8, ncol=2)
    axes[1].legend(loc="best", fontsize=8, ncol=2)
    axes[2].legend(loc="upper left", fontsize=8)
    walking = tr.time <= report.duration
    axes[0].set_title(
        f"{_subtitle(report)}\nCoM and capture point (omega = {omega:.2f} 1/s): "
        f"RMS error while walking {_rms(com_err[walking]):.1f} mm (CoM), "
        f"{_rms(cp_err[walking]):.1f} mm (capture point)",
        fontsize=10,
    )
    return _save(fig, path)


def _rms(values: np.ndarray) -> float:
    values = values[np.isfinite(values)]
    return float(np.sqrt(np.mean(values**2))) if len(values) else math.nan


def support_polygons(report, robot: Robot) -> tuple[np.ndarray, list[np.ndarray | None]]:
    """The measured support polygon at each contact measurement.

    A sole counts when it carries more than :data:`LOADED_SHARE` of the total normal force; its
    rectangle is placed at the measured ankle position and heading.

    Parameters
    ----------
    report : bipedlab.sim.metrics.WalkReport
        The measured walk.
    robot : Robot
        For the sole size.

    Returns
    -------
    rows, polygons : numpy.ndarray, list of (numpy.ndarray or None)
        The trace rows holding contact measurements (finite ``normal_force``) and, for each, the
        convex hull of the loaded soles' corners, (k, 2) vertices in hull order, m (world x, y), or
        None when no sole is loaded.
    """
    tr = report.trace
    rows = np.flatnonzero(np.isfinite(tr.normal_force))
    weight = np.nansum(tr.foot_force[rows], axis=1)
    polygons: list[np.ndarray | None] = []
    for k, w in zip(rows, weight):
        loaded = [side for side in (0, 1) if w > 0 and tr.foot_force[k, side] > LOADED_SHARE * w]
        if not loaded:
            polygons.append(None)
            continue
        _, corners = sole_rectangles(
            robot,
            tr.feet[k, loaded, :2],
            tr.feet_yaw[k, loaded],
            np.array([1 if s == 0 else -1 for s in loaded]),
        )
        pts = corners.reshape(-1, 2)
        polygons.append(pts[ConvexHull(pts).vertices])
    return rows, polygons


def cop_inside(cop: np.ndarray, polygon: np.ndarray, tolerance: float = INSIDE_TOLERANCE) -> bool:
    """Whether the point ``cop`` lies in the convex ``polygon``, within ``tolerance``.

    Parameters
    ----------
    cop : numpy.ndarray
        (2,) the point (x, y), m.
    polygon : numpy.ndarray
        (k, 2) vertices of a convex polygon, m, in either winding.
    tolerance : float
        Distance outside the polygon that still counts as inside, m.

    Returns
    -------
    bool
        True inside or on the polygon grown by about ``tolerance``.
    """
    # matplotlib grows or shrinks the polygon by ``radius`` depending on its winding: of the two
    # windings, one grows it, so "either" is the grown polygon.
    return bool(
        PolygonPath(polygon).contains_point(cop, radius=2 * tolerance)
        or PolygonPath(polygon[::-1]).contains_point(cop, radius=2 * tolerance)
    )


def plot_cop_zmp(report, pattern: WalkPattern, robot: Robot, path: str | os.PathLike) -> Path:
    """Measured CoP against planned ZMP, inside the measured support polygon (see the module docstring).

    Top: seen from above over the planned soles, CoP samples outside the support polygon marked
    ``x``; below: x and y (m) against time, with the polygon's extent as a band.

    Parameters
    ----------
    report : bipedlab.sim.metrics.WalkReport
        The measured walk (from :func:`bipedlab.sim.simulate_walk`).
    pattern : WalkPattern
        The pattern that was walked.
    robot : Robot
        For the sole size.
    path : path-like
        The PNG file, written atomically.

    Returns
    -------
    Path
        ``path``.
    """
    tr = report.trace
    rows, polygons = support_polygons(report, robot)
    keep = [
        i
        for i, (k, poly) in enumerate(zip(rows, polygons))
        if poly is not None and np.all(np.isfinite(tr.cop[k]))
    ]
    rows_k = rows[keep]
    polys = [polygons[i] for i in keep]
    inside = np.array([cop_inside(tr.cop[k], poly) for k, poly in zip(rows_k, polys)], dtype=bool)
    lo = np.array([poly.min(axis=0) for poly in polys]).reshape(-1, 2)
    hi = np.array([poly.max(axis=0) for poly in polys]).reshape(-1, 2)
    share = 100 * inside.mean() if len(inside) else math.nan

    fig = plt.figure(figsize=(11, 9), constrained_layout=True)
    grid = fig.add_gridspec(3, 1, height_ratios=(1.3, 1, 1))
    top = fig.add_subplot(grid[0])
    plan = pattern.footprints()
    _, corners = sole_rectangles(robot, plan.position, plan.yaw, plan.side)
    for poly, side in zip(corners, plan.side):
        color = LEFT_COLOR if side > 0 else RIGHT_COLOR
        top.add_patch(Polygon(poly, closed=True, facecolor=color, alpha=0.12, edgecolor=color))
    top.plot(pattern.zmp[:, 0], pattern.zmp[:, 1], color=ZMP_COLOR, lw=1.4, label="ZMP planned")
    cop = tr.cop[rows_k]
    top.plot(*cop[inside].T, ".", ms=2.5, color=COP_COLOR, label="CoP measured, inside support")
    if (~inside).any():
        top.plot(*cop[~inside].T, "x", ms=4, color="k", label="CoP measured, outside support")
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("x (forward) [m]")
    top.set_ylabel("y (left) [m]")
    top.grid(True, alpha=0.3)
    top.legend(loc="best", fontsize=8)
    top.set_title(
        f"{_subtitle(report)}\nCoP vs planned ZMP (planned soles shaded): {share:.1f} % "
        f"of {len(inside)} loaded samples inside the measured support polygon\ntracking "
        f"RMS {report.cop_tracking_rms * 1000:.1f} mm (each relative to its support "
        f"point)",
        fontsize=10,
    )
    t = tr.time[rows_k]
    axes = [fig.add_subplot(grid[1]), fig.add_subplot(grid[2])]
    axes[1].sharex(axes[0])
    for ax, i, name in ((axes[0], 0, "x (forward)"), (axes[1], 1, "y (left)")):
        ax.fill_between(
            t,
            lo[:, i],
            hi[:, i],
            step="mid",
            color="0.6",
            alpha=0.3,
            lw=0,
            label="measured support polygon (extent)",
        )
        ax.plot(tr.time, tr.zmp_reference[:, i], color=ZMP_COLOR, lw=1.4, label="ZMP planned")
        ax.plot(t, cop[:, i], ".", ms=2, color=COP_COLOR, label="CoP measured")
        ax.set_ylabel(f"{name} [m]")
        ax.grid(True, alpha=0.3)
    axes[1].set_xlabel("walk time [s]")
    _mark_fall(axes, report)
    axes[0].legend(loc="upper left", fontsize=8)
    return _save(fig, path)


def footprint_stands(pattern: WalkPattern) -> list[tuple[int, float, np.ndarray]]:
    """When and where each planned footprint is stood on.

    Parameters
    ----------
    pattern : WalkPattern
        The planned walk.

    Returns
    -------
    list of (int, float, numpy.ndarray)
        For each planned footprint, in touch-down order, that its foot rests on: its side (+1 left,
        -1 right), the middle (median) of the planned time the foot rests there, s, and its pose
        ``(x, y, yaw)``, m and rad.
    """
    plan = pattern.footprints()
    out = []
    for pos, yaw, side in zip(plan.position, plan.yaw, plan.side):
        foot = pattern.left_foot if side > 0 else pattern.right_foot
        on = np.flatnonzero(np.linalg.norm(foot[:, :2] - pos, axis=1) < 1e-6)
        if len(on):
            out.append(
                (int(side), float(np.median(pattern.time[on])), np.array([pos[0], pos[1], yaw]))
            )
    return out


def placement_errors(report, pattern: WalkPattern) -> np.ndarray:
    """Measured-minus-planned ankle position of each footprint, along and across the planned heading.

    The measured ankle is taken at the middle of the planned time the foot rests on the footprint
    (see :func:`footprint_stands`).

    Parameters
    ----------
    report : bipedlab.sim.metrics.WalkReport
        The measured walk.
    pattern : WalkPattern
        The pattern that was walked.

    Returns
    -------
    numpy.ndarray
        (k, 4) rows ``side, time, along, across``: side +1 left, -1 right; time, s; the errors
        along the heading (forward +) and across it (left +), m; NaN for a footprint after the
        fall or after the trace ends.
    """
    tr = report.trace
    rows = []
    for side, t, pose in footprint_stands(pattern):
        k = int(np.searchsorted(tr.time, t))
        if k >= len(tr.time) or (report.fell and t > report.fall_time):
            rows.append((side, t, math.nan, math.nan))
            continue
        d = tr.feet[k, 0 if side > 0 else 1, :2] - pose[:2]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        rows.append((side, t, c * d[0] + s * d[1], -s * d[0] + c * d[1]))
    return np.array(rows)


def plot_foot_placement(
    report, pattern: WalkPattern, robot: Robot, path: str | os.PathLike
) -> Path:
    """Planned footprints and where the feet stood (see the module docstring).

    Top: planned soles dashed, the measured sole at mid-stance filled; bottom: the placement errors
    along and across the heading per footprint, mm.

    Parameters
    ----------
    report : bipedlab.sim.metrics.WalkReport
        The measured walk (from :func:`bipedlab.sim.simulate_walk`).
    pattern : WalkPattern
        The pattern that was walked.
    robot : Robot
        For the sole size.
    path : path-like
        The PNG file, written atomically.

    Returns
    -------
    Path
        ``path``.
    """
    tr = report.trace
    stands = footprint_stands(pattern)
    err = placement_errors(report, pattern)
    fig, (top, bottom) = plt.subplots(
        2, 1, figsize=(11, 7.5), constrained_layout=True, height_ratios=(1.3, 1)
    )
    for (side, t, pose), e in zip(stands, err):
        color = LEFT_COLOR if side > 0 else RIGHT_COLOR
        _, planned = sole_rectangles(robot, pose[:2], pose[2], side)
        top.add_patch(Polygon(planned[0], closed=True, fill=False, edgecolor=color, ls="--"))
        if np.isfinite(e[2]):
            k = int(np.searchsorted(tr.time, t))
            leg = 0 if side > 0 else 1
            _, measured = sole_rectangles(robot, tr.feet[k, leg, :2], tr.feet_yaw[k, leg], side)
            top.add_patch(
                Polygon(measured[0], closed=True, facecolor=color, alpha=0.25, edgecolor=color)
            )
            top.plot(*tr.feet[k, leg, :2], "o", ms=3, color=color)
        top.plot(*pose[:2], "+", ms=6, color=color)
    top.plot([], [], "+", color="0.3", ls="--", label="planned footprint / ankle")
    top.plot([], [], "o", color="0.3", alpha=0.6, label="measured foot at mid-stance / ankle")
    top.set_aspect("equal", adjustable="datalim")
    top.autoscale_view()
    top.set_xlabel("x (forward) [m]")
    top.set_ylabel("y (left) [m]")
    top.grid(True, alpha=0.3)
    top.legend(loc="best", fontsize=8)
    finite = err[np.isfinite(err[:, 2])]
    worst = np.hypot(finite[:, 2], finite[:, 3]).max() * 1000 if len(finite) else math.nan
    top.set_title(
        f"{_subtitle(report)}\nFoot placement: {len(finite)} of {len(err)} footprints "
        f"stood on, largest error {worst:.1f} mm (blue left, red right)",
        fontsize=10,
    )
    idx = np.arange(len(err))
    bottom.axhline(0.0, color="0.5", lw=0.8)
    bottom.plot(idx, err[:, 2] * 1000, "o-", ms=4, color="tab:gray", label="along the heading")
    bottom.plot(idx, err[:, 3] * 1000, "s-", ms=4, color="tab:olive", label="across (left +)")
    for i, side in enumerate(err[:, 0]):
        bottom.axvspan(
            i - 0.4, i + 0.4, color=LEFT_COLOR if side > 0 else RIGHT_COLOR, alpha=0.06, lw=0
        )
    bottom.set_xlabel("footprint (touch-down order; 0, 1: the standing feet)")
    bottom.set_ylabel("measured - planned ankle [mm]")
    bottom.grid(True, alpha=0.3)
    bottom.legend(loc="best", fontsize=8)
    return _save(fig, path)


def plot_joint_tracking(report, pattern: WalkPattern, path: str | os.PathLike) -> Path:
    """Joint tracking error and servo torque against the limit, per leg (see the module docstring).

    Top: measured minus planned angle per joint, deg, in the robot's own joint convention; bottom:
    the servo torque, N m, with the torque limit dashed.

    Parameters
    ----------
    report : bipedlab.sim.metrics.WalkReport
        The measured walk (from :func:`bipedlab.sim.simulate_walk`).
    pattern : WalkPattern
        The pattern that was walked.
    path : path-like
        The PNG file, written atomically.

    Returns
    -------
    Path
        ``path``.
    """
    tr = report.trace
    names = pattern.joint_names
    err = np.degrees(tr.joint_angles - tr.joint_reference)
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), sharex=True, constrained_layout=True)
    colors = plt.get_cmap("tab10").colors
    half = len(names) // 2
    limits = tr.torque_limit
    for col, leg in enumerate(("left", "right")):
        cols = range(col * half, (col + 1) * half)
        for j, c in zip(cols, colors):
            label = names[j][2:] if names[j][1] == "_" else names[j]
            axes[0, col].plot(tr.time, err[:, j], lw=0.9, color=c, label=label)
            axes[1, col].plot(tr.time, tr.joint_torque[:, j], lw=0.9, color=c, label=label)
        for lim in np.unique(np.round(limits[list(cols)], 6)):
            axes[1, col].axhline(lim, color="k", ls="--", lw=1)
            axes[1, col].axhline(-lim, color="k", ls="--", lw=1)
        axes[1, col].plot([], [], "k--", lw=1, label="torque limit")
        # Headroom above the curves for the legends.
        top = float(np.nanmax(np.abs(err[:, list(cols)]))) if len(err) else 1.0
        axes[0, col].set_ylim(-1.15 * top, 1.9 * top)
        axes[1, col].set_ylim(-1.15 * limits[list(cols)].max(), 1.6 * limits[list(cols)].max())
        rms = _rms(err[:, list(cols)].ravel())
        axes[0, col].set_title(
            f"{leg} leg: measured - planned angle (RMS {rms:.2f} deg)", fontsize=10
        )
        peak = np.nanmax(np.abs(tr.joint_torque[:, list(cols)]) / limits[list(cols)])
        axes[1, col].set_title(
            f"{leg} leg: servo torque (peak {peak:.0%} of the limit)", fontsize=10
        )
        axes[0, col].set_ylabel("tracking error [deg]")
        axes[1, col].set_ylabel("torque [N m]")
        axes[1, col].set_xlabel("walk time [s]")
        for ax in axes[:, col]:
            ax.grid(True, alpha=0.3)
        axes[0, col].legend(loc="upper left", fontsize=7, ncol=3)
        axes[1, col].legend(loc="upper left", fontsize=7, ncol=4)
    _mark_fall(axes.ravel(), report)
    fig.suptitle(
        f"{_subtitle(report)}: joint tracking and servo torque (joint convention: the "
        f"robot's own axes)",
        fontsize=11,
    )
    return _save(fig, path)


def _save(fig, path: str | os.PathLike) -> Path:
    return save_figure(fig, path, dpi=110)
