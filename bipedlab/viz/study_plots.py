"""The speed studies' figures (:mod:`bipedlab.sim.study`): :func:`plot_speed_study` (planned: one
panel per generator, step length x single support) and :func:`plot_command_study` (commanded:
achieved against commanded speed per axis). Rendered off-screen (Agg), written atomically."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from bipedlab._io import save_figure

MARKERS = {
    "servo torque": ("X", "tab:red"),
    "ZMP margin": ("X", "tab:orange"),
    "leg length": ("s", "0.6"),
}
"""Marker and colour of each failure cause."""


def plot_speed_study(study, path: str | os.PathLike) -> Path:
    """Draw ``study`` to a PNG, atomically.

    Walked trials are discs coloured by measured speed; falls are crosses coloured by their cause;
    unplannable gaits are grey squares. Axes: step length (m) across, single support T_s (s) up.
    Dashed lines are the planned steady speed step_length / (T_s + T_d).

    Parameters
    ----------
    study : bipedlab.sim.study.SpeedStudy
        The trials.
    path : path-like
        The PNG file.

    Returns
    -------
    Path
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    gens = study.generators
    fig, axes = plt.subplots(
        1,
        len(gens),
        figsize=(5.2 * len(gens) + 1.2, 4.6),
        squeeze=False,
        sharey=True,
        constrained_layout=True,
    )
    speeds = [t.speed for t in study.trials if t.outcome == "walked"]
    vmax = max(speeds) if speeds else 1.0
    norm = matplotlib.colors.Normalize(0.0, vmax)
    scatter = None
    double = study.trials[0].double_support if study.trials else 0.0
    L = np.linspace(study.step_lengths.min() * 0.9, study.step_lengths.max() * 1.05, 50)
    T = np.linspace(study.single_supports.min() * 0.9, study.single_supports.max() * 1.05, 50)
    LL, TT = np.meshgrid(L, T)
    for ax, gen in zip(axes[0], gens):
        trials = study.of(gen)
        iso = ax.contour(
            LL, TT, LL / (TT + double), colors="0.75", linestyles="--", linewidths=0.8, levels=8
        )
        ax.clabel(iso, fmt="%.2f m/s", fontsize=7)
        walked = [t for t in trials if t.outcome == "walked"]
        if walked:
            scatter = ax.scatter(
                [t.step_length for t in walked],
                [t.single_support for t in walked],
                c=[t.speed for t in walked],
                cmap="viridis",
                norm=norm,
                s=90,
                edgecolors="k",
                linewidths=0.5,
                zorder=3,
            )
        for cause, (marker, colour) in MARKERS.items():
            failed = [t for t in trials if t.outcome != "walked" and t.limit == cause]
            ax.scatter(
                [t.step_length for t in failed],
                [t.single_support for t in failed],
                marker=marker,
                c=colour,
                s=80,
                zorder=3,
            )
        best = study.fastest(gen)
        if best is not None:
            ax.annotate(
                f"fastest {best.speed:.3f} m/s",
                (best.step_length, best.single_support),
                xytext=(6, 8),
                textcoords="offset points",
                fontsize=8,
            )
        ax.set_title(f"{gen} generator")
        ax.set_xlabel("step length, m")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("single support $T_s$, s")
    handles = [Line2D([], [], marker="o", ls="", mfc="w", mec="k", label="walked (colour: speed)")]
    handles += [
        Line2D([], [], marker=m, ls="", color=c, label=f"failed: {cause}")
        for cause, (m, c) in MARKERS.items()
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    if scatter is not None:
        fig.colorbar(scatter, ax=axes[0].tolist(), label="measured speed, m/s", shrink=0.9)
    fb = "with feedback" if study.feedback else "open loop"
    fig.suptitle(
        f"{study.robot} in MuJoCo: what limits the walking speed ({fb}, {study.distance:g} m "
        f"walks, $T_d$ = {double:g} s; dashed: planned steady speed)"
    )
    return save_figure(fig, path, dpi=110)


_COLOURS = {
    "servo speed": "tab:orange",
    "servo torque": "tab:red",
    "ZMP margin": "tab:purple",
    "leg length": "tab:brown",
}


def plot_command_study(study, path: str | os.PathLike) -> Path:
    """Achieved against commanded speed per axis: dots sustained, crosses coloured by their limit.

    One panel per axis with trials (m/s or rad/s on both axes), the line ``achieved = commanded``
    in grey and the fastest sustained speed dotted.

    Parameters
    ----------
    study : CommandStudy
        The study to draw.
    path : path-like
        The PNG file, written atomically.

    Returns
    -------
    Path
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    AXES, UNITS = study.AXES, study.UNITS
    axes_present = [a for a in AXES if any(t.axis == a for t in study.trials)] or list(AXES)
    fig, axs = plt.subplots(1, len(axes_present), figsize=(4.2 * len(axes_present), 3.8))
    axs = np.atleast_1d(axs)
    for ax, axis in zip(axs, axes_present):
        trials = sorted((t for t in study.trials if t.axis == axis), key=lambda t: abs(t.command))
        top = max([abs(t.command) for t in trials] + [1e-3])
        ax.plot([0, top], [0, top], color="0.7", lw=1, label="achieved = commanded")
        for t in trials:
            y = t.achieved if math.isfinite(t.achieved) else 0.0
            if t.sustained:
                ax.plot(t.command, y, "o", color="tab:green")
            else:
                ax.plot(t.command, y, "x", ms=9, mew=2, color=_COLOURS.get(t.limit, "k"))
        best = study.fastest(axis)
        if best is not None:
            ax.axhline(best.achieved, color="tab:green", ls=":", lw=1)
        ax.set_xlabel(f"commanded {axis} speed, {UNITS[axis]}")
        ax.set_ylabel(f"achieved, {UNITS[axis]}")
        ax.set_title(
            f"{axis}: fastest sustained "
            + (f"{best.achieved:.3g} {UNITS[axis]}" if best is not None else "none")
        )
        ax.grid(alpha=0.3)
    handles = [plt.Line2D([], [], marker="o", ls="", color="tab:green", label="sustained")]
    handles += [
        plt.Line2D([], [], marker="x", ls="", mew=2, color=c, label=f"fell/failed: {k}")
        for k, c in _COLOURS.items()
        if any(t.limit == k for t in study.trials)
    ]
    axs[0].legend(handles=handles, fontsize=8, loc="upper left")
    fig.suptitle(f"{study.robot}: walking on command, {study.duration:g} s per command")
    fig.tight_layout()
    return save_figure(fig, path)



__all__ = ["MARKERS", "plot_command_study", "plot_speed_study"]
