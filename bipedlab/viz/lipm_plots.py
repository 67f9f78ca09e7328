"""Figures of a LIPM walking pattern: top view, CoM/ZMP and joint angles vs time, a 3D stick animation.

Everything renders off-screen with matplotlib's Agg backend; the animation is written with the pillow
GIF writer at real-time pacing (one frame every 1/fps s of walk time).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from bipedlab._io import atomic_path, save_figure
from bipedlab.lipm.footsteps import sole_rectangles  # noqa: E402
from bipedlab.lipm.kinematics import LEFT, RIGHT, leg_fk, leg_points  # noqa: E402
from bipedlab.lipm.pattern import WalkPattern  # noqa: E402
from bipedlab.lipm.robots import Robot, get_robot  # noqa: E402

LEFT_COLOR, RIGHT_COLOR, COM_COLOR, ZMP_COLOR = "tab:blue", "tab:red", "k", "tab:orange"


def plot_top_view(pattern: WalkPattern, path: str | Path, robot: Robot | None = None) -> Path:
    """Footprints (soles), CoM path and ZMP path seen from above; x forward, y left, m.

    Parameters
    ----------
    pattern : WalkPattern
        The walk to draw.
    path : str or Path
        The PNG file (written atomically; its folder is created if missing).
    robot : Robot, optional
        The robot (default: the pattern's, by name), for the sole size.

    Returns
    -------
    Path
        ``path``.
    """
    robot = robot or get_robot(pattern.robot)
    plan = pattern.footprints()
    _, corners = sole_rectangles(robot, plan.position, plan.yaw, plan.side)
    fig, ax = plt.subplots(figsize=(10, 4.5), constrained_layout=True)
    for poly, side in zip(corners, plan.side):
        color = LEFT_COLOR if side == LEFT else RIGHT_COLOR
        ax.add_patch(Polygon(poly, closed=True, facecolor=color, alpha=0.15, edgecolor=color))
    ax.plot(*plan.position[plan.side == LEFT].T, "o", ms=3, color=LEFT_COLOR, label="left ankle")
    ax.plot(*plan.position[plan.side == RIGHT].T, "o", ms=3, color=RIGHT_COLOR, label="right ankle")
    ax.plot(pattern.zmp[:, 0], pattern.zmp[:, 1], "-", lw=1.2, color=ZMP_COLOR, label="ZMP")
    ax.plot(pattern.com[:, 0], pattern.com[:, 1], "-", lw=1.8, color=COM_COLOR, label="CoM")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (forward) [m]")
    ax.set_ylabel("y (left) [m]")
    ax.set_title(
        f"{pattern.robot}: {plan.n_steps} steps, {plan.path_length:.2f} m in "
        f"{pattern.duration:.2f} s, z_c = {pattern.com_height} m"
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path)


def plot_com_zmp(pattern: WalkPattern, path: str | Path) -> Path:
    """CoM, ZMP and sole x and y (m) and the CoM velocity (m/s) against time (s), world frame.

    Parameters
    ----------
    pattern : WalkPattern
        The walk to draw.
    path : str or Path
        The PNG file (written atomically; its folder is created if missing).

    Returns
    -------
    Path
        ``path``.
    """
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True, constrained_layout=True)
    t = pattern.time
    for ax, i, name in ((axes[0], 0, "x (forward)"), (axes[1], 1, "y (left)")):
        ax.plot(t, pattern.com[:, i], color=COM_COLOR, label="CoM")
        ax.plot(t, pattern.zmp[:, i], color=ZMP_COLOR, label="ZMP")
        ax.plot(t, pattern.left_foot[:, i], color=LEFT_COLOR, lw=0.8, alpha=0.7, label="left sole")
        ax.plot(
            t, pattern.right_foot[:, i], color=RIGHT_COLOR, lw=0.8, alpha=0.7, label="right sole"
        )
        ax.set_ylabel(f"{name} [m]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=8)
    axes[2].plot(t, pattern.com_velocity[:, 0], label="v_x")
    axes[2].plot(t, pattern.com_velocity[:, 1], label="v_y")
    axes[2].set_ylabel("CoM velocity [m/s]")
    axes[2].set_xlabel("time [s]")
    axes[2].grid(True, alpha=0.3)
    axes[2].legend(loc="upper right", fontsize=8)
    axes[0].set_title(f"{pattern.robot}: CoM and ZMP (z_c = {pattern.com_height} m)")
    return _save(fig, path)


def plot_pattern_joints(pattern: WalkPattern, path: str | Path) -> Path:
    """The 12 leg joint angles against time, one panel per leg, degrees, robot's joint convention.

    Parameters
    ----------
    pattern : WalkPattern
        The walk to draw.
    path : str or Path
        The PNG file (written atomically; its folder is created if missing).

    Returns
    -------
    Path
        ``path``.
    """
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True, constrained_layout=True)
    q = np.degrees(pattern.joint_angles)
    for ax, cols, leg in ((axes[0], range(6), "left"), (axes[1], range(6, 12), "right")):
        for j in cols:
            ax.plot(pattern.time, q[:, j], label=pattern.joint_names[j])
        ax.set_ylabel(f"{leg} leg angle [deg]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=3)
    axes[1].set_xlabel("time [s]")
    axes[0].set_title(f"{pattern.robot}: leg joint angles ({pattern.robot} joint convention)")
    return _save(fig, path)


def plot_pattern(
    pattern: WalkPattern, out_dir: str | Path, robot: Robot | None = None
) -> list[Path]:
    """All pattern figures into ``out_dir``: top_view.png, com_zmp.png, joint_angles.png.

    Parameters
    ----------
    pattern : WalkPattern
        The walk to draw.
    out_dir : str or Path
        The folder (created if missing); files there of these names are replaced.
    robot : Robot, optional
        The robot (default: the pattern's, by name), for the sole size.

    Returns
    -------
    list of Path
        The three files.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [
        plot_top_view(pattern, out / "top_view.png", robot),
        plot_com_zmp(pattern, out / "com_zmp.png"),
        plot_pattern_joints(pattern, out / "joint_angles.png"),
    ]


def animation_frames(pattern: WalkPattern, fps: float) -> np.ndarray:
    """Sample indices of the animation frames: one every 1/fps s of walk time, from 0 to the end.

    Parameters
    ----------
    pattern : WalkPattern
        The walk.
    fps : float
        Frames per second of walk time.

    Returns
    -------
    numpy.ndarray
        Indices into the pattern's samples, one per frame (the first sample at or after each frame
        time).
    """
    n = int(math.floor(pattern.duration * fps + 1e-9)) + 1
    return np.searchsorted(pattern.time, np.arange(n) / fps - 1e-9).clip(0, pattern.n_samples - 1)


def _stick_points(robot: Robot, pattern: WalkPattern):
    """World-frame leg polylines (n, 2 legs, 5 points, 3) and sole outlines (n, 2, 5, 3) from FK."""
    pelvis = pattern.pelvis_position(robot)
    c, s = np.cos(pattern.pelvis_yaw), np.sin(pattern.pelvis_yaw)
    rot = np.zeros((len(c), 3, 3))
    rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1], rot[:, 2, 2] = c, -s, s, c, 1.0
    legs, soles = [], []
    hx, hy = robot.foot_length / 2, robot.foot_width / 2
    for side, cols in ((LEFT, slice(0, 6)), (RIGHT, slice(6, 12))):
        q = pattern.joint_angles[:, cols]
        pts = leg_points(robot, side, q)  # pelvis frame, from the joint angles themselves
        legs.append(pelvis[:, None, :] + np.einsum("nij,nkj->nki", rot, pts))
        sole, r_foot = leg_fk(robot, side, q)
        ox, oy = robot.sole_center[0], side * robot.sole_center[1]
        local = np.array(
            [
                [ox + hx, oy + hy, 0],
                [ox - hx, oy + hy, 0],
                [ox - hx, oy - hy, 0],
                [ox + hx, oy - hy, 0],
                [ox + hx, oy + hy, 0],
            ]
        )
        outline = sole[:, None, :] + np.einsum("nij,kj->nki", r_foot, local)
        soles.append(pelvis[:, None, :] + np.einsum("nij,nkj->nki", rot, outline))
    return np.stack(legs, 1), np.stack(soles, 1), pelvis


def animate_pattern(
    pattern: WalkPattern, path: str | Path, robot: Robot | None = None, fps: float = 20.0
) -> tuple[Path, int]:
    """A 3D stick figure with feet walking the pattern, as a GIF at real-time pacing.

    Legs are drawn from the joint angles by forward kinematics, so the figure shows what the servos
    are sent, not the planned foot poses.

    Parameters
    ----------
    pattern : WalkPattern
        The walk to draw.
    path : str or Path
        The GIF file, written atomically (through a temporary file beside it, moved into place when
        complete; an error leaves any existing file as it was). Its folder is created if missing.
    robot : Robot, optional
        The robot (default: the pattern's, by name), for the sole size.
    fps : float
        Frames per second of walk time, 1/s; one frame every ``1/fps`` s.

    Returns
    -------
    path, n_frames : Path, int
        The file and its number of frames.
    """
    robot = robot or get_robot(pattern.robot)
    frames = animation_frames(pattern, fps)
    legs, soles, pelvis = _stick_points(robot, pattern)
    fig = plt.figure(figsize=(5, 4.2), dpi=80)
    ax = fig.add_subplot(projection="3d")
    plan = pattern.footprints()
    _, corners = sole_rectangles(robot, plan.position, plan.yaw, plan.side)
    for poly, side in zip(corners, plan.side):
        loop = np.vstack([poly, poly[:1]])
        ax.plot(
            loop[:, 0],
            loop[:, 1],
            0 * loop[:, 0],
            lw=0.6,
            alpha=0.4,
            color=LEFT_COLOR if side == LEFT else RIGHT_COLOR,
        )
    ax.plot(
        pattern.com[:, 0],
        pattern.com[:, 1],
        0 * pattern.com[:, 0],
        lw=0.8,
        color=COM_COLOR,
        alpha=0.4,
    )
    artists = {
        "legs": [
            ax.plot([], [], [], "-o", ms=2, lw=2, color=c)[0] for c in (LEFT_COLOR, RIGHT_COLOR)
        ],
        "soles": [ax.plot([], [], [], "-", lw=1.5, color=c)[0] for c in (LEFT_COLOR, RIGHT_COLOR)],
        "pelvis": ax.plot([], [], [], "-", lw=3, color="0.3")[0],
        "trunk": ax.plot([], [], [], "-", lw=3, color="0.3")[0],
        "com": ax.plot([], [], [], "o", ms=6, color=COM_COLOR)[0],
        "zmp": ax.plot([], [], [], "x", ms=7, color=ZMP_COLOR)[0],
    }
    height = float(pattern.com_height) * 1.15
    span = max(0.3, 1.6 * height)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_zlim(0, height)
    ax.set_box_aspect((span, span, height))  # metres look the same along every axis
    title = ax.set_title("")
    torso = np.array([0.0, 0.0, 0.45 * height])

    def draw(i: int):
        k = frames[i]
        for j in range(2):
            artists["legs"][j].set_data_3d(*legs[k, j].T)
            artists["soles"][j].set_data_3d(*soles[k, j].T)
        hips = np.stack([legs[k, 0, 0], legs[k, 1, 0]])
        artists["pelvis"].set_data_3d(*hips.T)
        trunk = np.stack([pelvis[k], pelvis[k] + torso])  # a stick for the upper body
        artists["trunk"].set_data_3d(*trunk.T)
        artists["com"].set_data_3d([pattern.com[k, 0]], [pattern.com[k, 1]], [pattern.com[k, 2]])
        artists["zmp"].set_data_3d([pattern.zmp[k, 0]], [pattern.zmp[k, 1]], [0.0])
        cx, cy = pattern.com[k, 0], pattern.com[k, 1]
        ax.set_xlim(cx - span / 2, cx + span / 2)
        ax.set_ylim(cy - span / 2, cy + span / 2)
        title.set_text(f"{pattern.robot}  t = {pattern.time[k]:5.2f} s")
        return []

    anim = FuncAnimation(fig, draw, frames=len(frames), interval=1000.0 / fps, blit=False)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        # through a temporary beside the target: an interrupted render leaves no half GIF
        with atomic_path(path) as tmp:
            anim.save(str(tmp), writer=PillowWriter(fps=fps), dpi=80)
    finally:
        plt.close(fig)
    return path, len(frames)


def _save(fig, path: str | Path) -> Path:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    return save_figure(fig, path, dpi=110)
