"""The passive walker in MuJoCo against the hybrid model (:func:`bipedlab.sim.walk_in_mujoco`).

:func:`plot_mujoco_walk` draws, per step: the step time and the step length in MuJoCo beside the
hybrid model's gait (its ±1 % band shaded) and beside the hybrid model's own step from the state
MuJoCo measured; the state MuJoCo measured at each heel strike minus the gait's fixed point (angles
and rates apart); and the torque the stabilizer held during each step (for a walker without an input:
how far MuJoCo's impact was from the plastic impact map, and the stance foot's slip).

matplotlib runs on the Agg backend: nothing opens a window.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from bipedlab._io import save_figure


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


MUJOCO_COLOR = "C0"
HYBRID_COLOR = "C3"


def _per_step(ax, k, measured, gait_value, predicted, unit: str, what: str) -> None:
    ax.axhspan(
        0.99 * gait_value, 1.01 * gait_value, color=HYBRID_COLOR, alpha=0.10, lw=0, label="±1 %"
    )
    ax.axhline(
        gait_value,
        color=HYBRID_COLOR,
        lw=1.2,
        ls="--",
        label=f"hybrid model's gait: {gait_value:.5f} {unit}",
    )
    ax.plot(
        k,
        predicted,
        ls="none",
        marker="x",
        ms=5,
        color=HYBRID_COLOR,
        alpha=0.7,
        label="hybrid model's step from MuJoCo's state",
    )
    ax.plot(k, measured, ls="-", lw=0.8, marker="o", ms=3, color=MUJOCO_COLOR, label="MuJoCo")
    ax.set_xlabel("step")
    ax.set_ylabel(f"{what}, {unit}")
    lo, hi = 0.985 * gait_value, 1.015 * gait_value
    if len(measured):
        lo = min(lo, float(np.nanmin(measured)))
        hi = max(hi, float(np.nanmax(measured)))
    ax.set_ylim(lo - 0.05 * (hi - lo), hi + 0.25 * (hi - lo))
    ax.legend(loc="upper right", fontsize=7.5, frameon=False, ncol=2)


def plot_mujoco_walk(walk: Any, path: str | Path | None = None):
    """The figure of a MuJoCo walk against the hybrid model (see the module docstring).

    Parameters
    ----------
    walk : MujocoWalk
        From :func:`bipedlab.sim.walk_in_mujoco`.
    path : path-like, optional
        Save there (.png, .svg, .pdf) and close the figure.

    Returns
    -------
    matplotlib.figure.Figure or Path
        The figure, or the path it was saved to.
    """
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11.5, 7.2), constrained_layout=True)
    n = walk.steps_walked
    k = np.arange(n)
    _per_step(axes[0, 0], k, walk.step_times, walk.gait_period, walk.hybrid_times, "s", "step time")
    _per_step(
        axes[0, 1],
        k,
        walk.step_lengths,
        walk.gait_step_length,
        walk.hybrid_lengths,
        "m",
        "step length",
    )
    axes[0, 0].set_title("Step time: heel strike to heel strike", fontsize=10)
    axes[0, 1].set_title("Step length: between the feet at heel strike", fontsize=10)

    ax = axes[1, 0]
    names = walk.state_names
    n_q = len(names) // 2
    dev = walk.states[1:] - walk.x_star if n else np.zeros((0, len(names)))
    for i, name in enumerate(names):
        ls = "-" if i < n_q else ":"
        ax.plot(k, 1e3 * dev[:, i], ls=ls, lw=1.2, color=f"C{i % n_q}", label=name)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel("step (the state at its end)")
    ax.set_ylabel("measured - fixed point, mrad (rates: mrad/s)")
    ax.set_title("State MuJoCo measured at each heel strike, minus the gait's", fontsize=10)
    ax.legend(
        ncol=2,
        fontsize=7.5,
        frameon=False,
        loc="best",
        title="solid: angles, dotted: rates",
        title_fontsize=7.5,
    )

    ax = axes[1, 1]
    if walk.torques.size and np.any(walk.torques != 0.0):
        ax.plot(np.arange(len(walk.torques)), walk.torques, marker="o", ms=3, lw=0.8, color="C4")
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_xlabel("step")
        ax.set_ylabel("u, N m (u* = 0 on the gait)")
        ax.set_title(f"Torque held between torso and stance leg ({walk.controller})", fontsize=10)
    else:
        ax.semilogy(
            k,
            walk.impact_errors,
            marker="o",
            ms=3,
            lw=0.8,
            color="C4",
            label="rates after MuJoCo's impact - plastic map, rad/s",
        )
        ax.semilogy(
            k,
            np.abs(walk.slips),
            marker="s",
            ms=3,
            lw=0.8,
            color="C5",
            label="stance foot slip during the step, m",
        )
        ax.set_xlabel("step")
        ax.set_ylabel("rate error, rad/s; slip, m")
        ax.set_title("MuJoCo's contact against the hybrid model's assumptions", fontsize=10)
        ax.legend(fontsize=7.5, frameon=False)
    outcome = f"fell in step {n}: {walk.fall_reason}" if walk.fell else f"walked {n} steps"
    s = walk.summary()
    fig.suptitle(
        f"{walk.model} walker in MuJoCo vs the hybrid model, slope {walk.slope:g} rad, "
        f"controller {walk.controller}:\n{outcome}; period {100 * s['period_error']:+.3f} %, "
        f"step length {100 * s['step_length_error']:+.3f} % (mean vs gait)",
        fontsize=10.5,
    )
    from matplotlib.ticker import MaxNLocator

    for ax in axes.flat:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if path is None:
        return fig
    return save_figure(fig, path)


__all__ = ["plot_mujoco_walk"]
