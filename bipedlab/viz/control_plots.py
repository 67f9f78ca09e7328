"""Closed-loop walking plots: error and torque per step, stabilized vs passive."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from bipedlab._io import save_figure
from bipedlab.passive.control.closed_loop import ClosedLoopWalk


def plot_convergence(walks: Sequence[tuple[str, ClosedLoopWalk]], path: str | Path) -> Path:
    """``|x_k - x*|`` (log scale) and the hip torque per step for each labelled walk; a fall is marked.

    The top panel is the norm of the state error after each heel strike (mixed units: rad and rad/s,
    floored at 1e-16 for the log axis), with an ``x`` at the last step of a walk that fell; the bottom
    panel is the hip torque ``u_k`` applied during step ``k``, N m.

    Parameters
    ----------
    walks : sequence of (str, ClosedLoopWalk)
        The walks to draw, each with its legend label; colours ``C0``, ``C1``, ... in this order.
    path : str or Path
        The figure file (PNG, or SVG/PDF by extension), written atomically; its folder is created if
        missing.

    Returns
    -------
    Path
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, (ax_e, ax_u) = plt.subplots(2, 1, figsize=(7.5, 6), sharex=True, constrained_layout=True)
    for i, (label, w) in enumerate(walks):
        color = f"C{i}"
        k = np.arange(len(w.errors))
        ax_e.semilogy(
            k,
            np.maximum(w.errors, 1e-16),
            "-o",
            ms=2.5,
            color=color,
            label=label
            + (f" (fell in step {w.steps_walked + 1}: {w.fall.reason})" if w.fell else ""),
        )
        if w.fell:
            ax_e.plot(k[-1], max(w.errors[-1], 1e-16), "x", ms=10, mew=2, color=color)
        if w.torques.size:
            ax_u.plot(np.arange(len(w.torques)), w.torques, "-o", ms=2.5, color=color, label=label)
    ax_e.set_ylabel(r"state error $|x_k - x^*|$ (rad, rad/s)")
    ax_e.set_title("Step-to-step stabilizer: error after each heel strike")
    ax_e.grid(True, which="both", alpha=0.3)
    ax_e.legend(fontsize=8)
    ax_u.set_xlabel("step k")
    ax_u.set_ylabel("hip torque u_k (N m)")
    ax_u.grid(True, alpha=0.3)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    return save_figure(fig, path, dpi=120)
