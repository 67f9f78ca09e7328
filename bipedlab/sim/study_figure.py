"""The speed-study figure: one panel per generator, step length x single support."""

from __future__ import annotations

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
