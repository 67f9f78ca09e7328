"""A walk on command in MuJoCo, as measured: one figure (PNG), :func:`plot_command_walk`.

Four panels: the path seen from above (the CoM, and each foot where it touched down, as measured),
the forward and sideways speed and the turn rate against the command (the one velocity of
:func:`bipedlab.sim.metrics.heading_velocity`: a sliding window of two steps in the torso's heading
frame, the series the report's segments average), and the centre of pressure's margin inside the
loaded sole in single support (:func:`bipedlab.sim.metrics.cop_margin`) with the ticks on which a
servo was saturated. Renders off-screen (Agg); written atomically.
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from bipedlab._io import save_figure  # noqa: E402
from bipedlab.sim.metrics import cop_margin, heading_velocity  # noqa: E402


def landings(report) -> list[tuple[int, np.ndarray]]:
    """Where each foot landed: at every tick a foot touches down (it is on the ground as measured,
    :data:`bipedlab.sim.sensing.CONTACT_LOAD`, and was not the tick before), its ankle (x, y), with
    the side (+1 left, -1 right), in time order.

    Parameters
    ----------
    report : bipedlab.sim.metrics.CommandWalkReport

    Returns
    -------
    list[tuple[int, numpy.ndarray]]
    """
    tr = report.trace
    support = np.asarray(tr.support_measured)
    events = []
    for side, index, codes in ((1, 0, (0, 1)), (-1, 1, (0, -1))):
        on = np.isin(support, codes)
        for k in np.flatnonzero(on[1:] & ~on[:-1]) + 1:
            events.append((int(k), side, np.asarray(tr.feet[k, index, :2], dtype=float)))
    return [(side, point) for _, side, point in sorted(events, key=lambda e: e[0])]


def plot_command_walk(report, path: str | os.PathLike, robot) -> Path:
    """The figure of the module docstring for one command walk.

    Parameters
    ----------
    report : bipedlab.sim.metrics.CommandWalkReport
    path : str or os.PathLike
        The PNG to write (the velocity window is two of the report's ``step_time``).
    robot : bipedlab.lipm.robots.Robot
        The robot (its sole, for the CoP margin).

    Returns
    -------
    pathlib.Path
    """
    tr = report.trace
    t = tr.time
    fig = plt.figure(figsize=(13, 8.5))
    grid = fig.add_gridspec(3, 2, width_ratios=(1.0, 1.25))
    top = fig.add_subplot(grid[:, 0])
    axes = [fig.add_subplot(grid[i, 1]) for i in range(3)]
    for i in range(1, 3):
        axes[i].sharex(axes[0])
    status = (
        f"fell at {report.fall_time:.2f} s ({report.fall_reason})"
        if report.fell
        else ("stopped standing" if report.standing_at_end else "did not come to rest")
    )
    fig.suptitle(
        f"{report.robot}: walking on command, {report.steps} steps ({report.steps_adjusted} "
        f"adjusted), {status}; servos saturated {report.saturated_fraction:.0%} of the time",
        fontsize=10,
    )
    if len(t):
        com = tr.com[:, :2]
        top.plot(com[:, 0], com[:, 1], color="k", lw=1.2, label="CoM")
        for side, colour, name in ((1, "tab:blue", "left foot"), (-1, "tab:red", "right foot")):
            pts = np.array([p for s, p in landings(report) if s == side]).reshape(-1, 2)
            top.plot(pts[:, 0], pts[:, 1], "s", ms=4, color=colour, label=f"{name} landed")
        for seg in report.segments:
            k = min(int(np.searchsorted(t, seg.start)), len(t) - 1)
            top.annotate(f"{seg.start:g} s", com[k], fontsize=7, color="0.3")
        top.plot(*com[0], "o", color="tab:green", label="start")
        top.plot(*com[-1], "x", color="k", ms=8, label="end")
        top.set_aspect("equal", adjustable="datalim")
        top.set_xlabel("x, m")
        top.set_ylabel("y, m")
        top.set_title("path from above", fontsize=9)
        top.legend(fontsize=7, loc="best")
        tc, vel = heading_velocity(t, com, tr.torso_rpy[:, 2], 2.0 * report.step_time)
        cmd = tr.command
        labels = ("forward, m/s", "sideways, m/s")
        for j, (ax, label) in enumerate(zip(axes[:2], labels)):
            ax.plot(t, cmd[:, j], color="0.5", drawstyle="steps-post", label="command")
            ax.plot(tc, vel[:, j], color="tab:blue", label="measured (two-step window)")
            ax.set_ylabel(label, fontsize=8)
        twin = axes[1].twinx()
        twin.plot(t, cmd[:, 2], color="0.5", ls=":", drawstyle="steps-post")
        twin.plot(tc, vel[:, 2], color="tab:orange", label="turn rate, measured")
        twin.set_ylabel("turn rate, rad/s (dotted: command)", fontsize=8, color="tab:orange")
        axes[0].legend(fontsize=7, loc="best")
        margin = cop_margin(tr, robot.foot_length, robot.foot_width, robot.sole_center) * 1000
        axes[2].plot(t, margin, ".", ms=1.5, color="tab:green", label="CoP margin in the sole")
        sat = tr.saturated
        axes[2].plot(
            t[sat], np.zeros(int(sat.sum())), "|", color="tab:red", ms=6, label="saturated"
        )
        axes[2].set_ylabel("CoP margin, mm", fontsize=8)
        axes[2].set_xlabel("time since the first command, s")
        axes[2].legend(fontsize=7, loc="best")
        if report.fell:
            for ax in axes:
                ax.axvline(report.fall_time, color="k", ls="--", lw=0.8)
    for ax in (top, *axes):
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=8)
    fig.tight_layout()
    return save_figure(fig, path, dpi=110)


__all__ = ["landings", "plot_command_walk"]
