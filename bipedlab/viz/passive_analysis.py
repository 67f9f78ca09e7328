"""Figures of the passive analyses: a basin of attraction, the bifurcation diagram, a robustness study.

``plot_basin``: heat map of the steps survived over a basin grid, the converged set hatched.
``plot_bifurcation``: the attractor of long walks (black dots) with the continued period-k branches
over it (solid where stable, dashed where unstable) and the located flips.
``plot_robustness``: the largest surviving perturbation per direction and controller, and the passive
walker's steps against the perturbation size.

Each writes its figure atomically (a temporary file in the same folder, then a rename) and returns its
path; matplotlib runs on the Agg backend.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from bipedlab._io import atomic_path
from bipedlab.errors import ParameterError
from bipedlab.passive.analysis.basins import Basin
from bipedlab.passive.analysis.bifurcation import (
    QUANTITIES,
    QUANTITY_LABELS,
    AttractorDiagram,
    Cascade,
)
from bipedlab.passive.control.robustness import RobustnessStudy, config_label
from bipedlab.passive.models.base import WalkerModel


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _write(fig, path: str | os.PathLike, **savefig_kw) -> Path:
    """Write ``fig`` to ``path`` atomically (its folder created) and close it.

    Parameters
    ----------
    fig : matplotlib Figure
    path : path
        Output file; the format follows the suffix (PNG, PDF, SVG).
    **savefig_kw
        Passed to ``fig.savefig``.

    Returns
    -------
    Path
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_path(out) as tmp:
            fig.savefig(tmp, format=out.suffix.lstrip(".") or "png", **savefig_kw)
    finally:
        _plt().close(fig)
    return out


def state_unit(model: WalkerModel, index: int) -> str:
    """Unit of state coordinate ``index``: ``rad`` for angles, ``rad/s`` for rates (or the model's
    ``state_units`` when it declares them).

    Parameters
    ----------
    model : WalkerModel
    index : int
        State coordinate.

    Returns
    -------
    str
    """
    units = getattr(model, "state_units", None)
    if units:
        return units[index]
    return "rad" if index < model.n_q else "rad/s"


def plot_basin(
    result: Basin,
    path: str | os.PathLike,
    model: WalkerModel | None = None,
    *,
    title: str | None = None,
) -> Path:
    """Heat map of the steps survived over the grid, the converged set outlined and hatched.

    Parameters
    ----------
    result : Basin
    path : path
        Figure file (PNG, PDF, SVG), written atomically.
    model : WalkerModel, optional
        For the axis units (default: rebuilt from ``result.spec``).
    title : str, optional

    Returns
    -------
    Path
    """
    plt = _plt()
    from matplotlib.patches import Patch
    from matplotlib.ticker import MaxNLocator

    i, j = result.spec.plane
    if model is None:
        model = result.spec.model()
    ua, ub = state_unit(model, i), state_unit(model, j)
    fig, ax = plt.subplots(figsize=(7.2, 5.6), dpi=120)
    va, vb = result.offsets_a, result.offsets_b
    top = max(1, int(result.steps.max()))
    mesh = ax.pcolormesh(
        va, vb, result.steps.T, shading="nearest", cmap="viridis", vmin=0, vmax=top
    )
    cbar = fig.colorbar(mesh, ax=ax)
    cbar.set_label(f"steps survived (of {result.spec.steps})")
    handles = []
    conv = result.converged.T
    if conv.any():
        if conv.shape[0] > 1 and conv.shape[1] > 1:
            ax.contourf(
                va, vb, conv.astype(float), levels=[0.5, 1.5], colors="none", hatches=["////"]
            )
            ax.contour(va, vb, conv.astype(float), levels=[0.5], colors="white", linewidths=1.2)
        else:
            A, B = np.meshgrid(va, vb)
            ax.plot(A[conv], B[conv], "w.", ms=3)
        handles.append(
            Patch(
                facecolor="none",
                edgecolor="white",
                hatch="////",
                label=f"converged to the gait ({int(result.converged.sum())} points)",
            )
        )
    ax.plot([0], [0], marker="+", color="red", ms=12, mew=2, ls="none")
    handles.append(
        plt.Line2D(
            [], [], marker="+", color="red", ms=10, mew=2, ls="none", label="gait fixed point"
        )
    )
    ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.6)
    a, b = result.plane
    ax.set_xlabel(f"{a} - {a}* ({ua})")
    ax.set_ylabel(f"{b} - {b}* ({ub})")
    ctrl = "feedback u = -L (x - x*)" if result.spec.gain is not None else "passive (no control)"
    conv_text = "" if result.converged.any() else ", no point converged"
    head = title or f"Basin of the {result.model_name} gait, slope {result.spec.slope:g} rad"
    ax.set_title(f"{head}\n{ctrl}, {result.spec.steps} steps{conv_text}", fontsize=10)
    ax.xaxis.set_major_locator(MaxNLocator(6))
    ax.yaxis.set_major_locator(MaxNLocator(8))
    fig.tight_layout()
    return _write(fig, path)


_BRANCH_COLORS = {1: "tab:blue", 2: "tab:red", 4: "tab:green", 8: "tab:purple", 16: "tab:orange"}


def plot_bifurcation(
    diagram: AttractorDiagram | None,
    cascade: Cascade | None,
    path: str | os.PathLike,
    *,
    quantity: str = "period",
    title: str | None = None,
    slope_unit: str = "rad",
) -> Path:
    """Draw the attractor points (black dots) with the continued branches over them (solid where
    stable, dashed where unstable) and the located flips.

    Parameters
    ----------
    diagram : AttractorDiagram or None
    cascade : Cascade or None
    path : path
        Figure file (PNG, PDF, SVG), written atomically.
    quantity : {"period", "step_length", "stance"}
        Step duration (s), step length (m) or post-impact stance angle (rad).
    title : str, optional
    slope_unit : {"rad", "deg"}
        Unit of the slope axis.

    Returns
    -------
    Path
    """
    plt = _plt()

    if quantity not in QUANTITIES:
        raise ParameterError("quantity", quantity, f"one of {', '.join(QUANTITIES)}")
    scale = 180.0 / math.pi if slope_unit == "deg" else 1.0
    fig, ax = plt.subplots(figsize=(9, 5.5), dpi=130)
    if diagram is not None:
        v = diagram.values(quantity)
        xs = np.repeat(diagram.slopes[:, None], v.shape[1], axis=1)
        ok = np.isfinite(v)
        ms = 1.0 if diagram.slopes.size > 120 else 2.0
        ax.plot(
            xs[ok] * scale,
            v[ok],
            ".",
            color="k",
            markersize=ms,
            alpha=0.7,
            rasterized=True,
            label=f"last {diagram.n_keep} of {diagram.n_transient + diagram.n_keep} steps",
        )
        if diagram.fell.any():
            y0 = np.nanmin(v) if np.isfinite(v).any() else 0.0
            ax.plot(
                diagram.slopes[diagram.fell] * scale,
                np.full(diagram.fell.sum(), y0),
                "x",
                color="0.6",
                markersize=3,
                label="fell",
            )
    lo_x = hi_x = None
    if diagram is not None and diagram.slopes.size:
        lo_x, hi_x = float(diagram.slopes[0]), float(diagram.slopes[-1])
    if cascade is not None:
        births = {2 * f.k: f for f in cascade.flips}
        for br in cascade.branches:
            if not br.orbits:
                continue
            col = _BRANCH_COLORS.get(br.k, "tab:gray")
            s = br.slopes
            vals = br.values(quantity)
            st = br.stable
            f = births.get(br.k)
            if f is not None and f.slope < s[0]:  # start the doubled branch at its flip
                s = np.concatenate([[f.slope], s])
                v0 = np.tile(f.orbit.values(quantity), br.k // f.k)
                # the same phase as the branch's first orbit (its first state may be any of them)
                shifts = [np.roll(v0, -r) for r in range(br.k)]
                v0 = min(shifts, key=lambda w: float(np.sum((w - vals[0]) ** 2)))
                vals = np.vstack([v0[None, :], vals])
                st = np.concatenate([[bool(st[0])], st])
            keep = np.ones(s.size, dtype=bool)
            if lo_x is not None:
                keep = (s >= lo_x - 1e-12) & (s <= hi_x + 1e-12)
            s, vals, st = s[keep] * scale, vals[keep], st[keep]
            if s.size == 0:
                continue
            for j in range(br.k):
                y = vals[:, j]
                ys = np.where(st, y, np.nan)
                yu = np.where(~st, y, np.nan)
                for a in range(len(st) - 1):  # join the stable and unstable pieces where they meet
                    if st[a] != st[a + 1]:
                        yu[a], yu[a + 1] = y[a], y[a + 1]
                ax.plot(
                    s,
                    ys,
                    "-",
                    color=col,
                    lw=1.4,
                    label=f"period {br.k}, stable" if j == 0 and st.any() else None,
                )
                ax.plot(
                    s,
                    yu,
                    "--",
                    color=col,
                    lw=0.9,
                    alpha=0.7,
                    label=f"period {br.k}, unstable" if j == 0 and (~st).any() else None,
                )
        lines = []
        for f in cascade.flips:
            if lo_x is not None and not (lo_x <= f.slope <= hi_x):
                continue
            ax.axvline(
                f.slope * scale,
                color=_BRANCH_COLORS.get(2 * f.k, "tab:gray"),
                lw=0.7,
                ls=":",
                alpha=0.9,
            )
            lines.append(
                f"flip {f.k}\u2192{2 * f.k}: {f.slope:.7f} rad ({math.degrees(f.slope):.4f}\u00b0)"
            )
        if lines:
            ax.text(
                0.01,
                0.01,
                "\n".join(lines),
                transform=ax.transAxes,
                fontsize=7,
                va="bottom",
                ha="left",
                family="monospace",
                bbox=dict(boxstyle="round", facecolor="white", alpha=0.85, edgecolor="0.7"),
            )
    unit = "deg" if slope_unit == "deg" else "rad"
    ax.set_xlabel(f"slope ({unit})")
    ax.set_ylabel(QUANTITY_LABELS[quantity])
    name = diagram.model if diagram is not None else (cascade.model if cascade is not None else "")
    ax.set_title(title or f"Period-doubling route to chaos: the {name} walker")
    ax.legend(loc="upper left", fontsize=7, markerscale=4)
    ax.grid(alpha=0.25)
    if slope_unit != "deg":
        top = ax.secondary_xaxis("top", functions=(np.degrees, np.radians))
        top.set_xlabel("slope (deg)", fontsize=8)
        top.tick_params(labelsize=7)
    fig.tight_layout()
    return _write(fig, path)


def plot_robustness(study: RobustnessStudy, path: str | Path) -> Path:
    """Bar chart of the margins per direction and controller (log scale), and the passive walker's
    steps walked against the perturbation magnitude.

    Parameters
    ----------
    study : RobustnessStudy
    path : path
        PNG file, written atomically.

    Returns
    -------
    Path
    """
    plt = _plt()

    path = Path(path)
    directions = list(dict.fromkeys(m.direction for m in study.margins))
    labels = list(
        dict.fromkeys(
            config_label(m.controller, m.torque_limit)
            for m in study.margins
            if m.controller != "none"
        )
    )
    fig, (ax, bx) = plt.subplots(
        2, 1, figsize=(11, 8.5), height_ratios=(3, 2), layout="constrained"
    )
    width = 0.8 / max(len(labels), 1)
    x = np.arange(len(directions))
    positive = [m.margin for m in study.margins if m.margin > 0]
    floor = min(positive) / 3 if positive else study.config["min_magnitude"]
    for i, label in enumerate(labels):
        by_dir = {
            m.direction: m
            for m in study.margins
            if config_label(m.controller, m.torque_limit) == label
        }
        vals = np.array([by_dir[d].margin if d in by_dir else np.nan for d in directions])
        ax.bar(
            x + (i - (len(labels) - 1) / 2) * width, vals - floor, width, bottom=floor, label=label
        )
    ax.set_yscale("log")
    ax.set_ylim(floor, 1.0)
    ax.set_xticks(x, directions, rotation=45, ha="right")
    ax.set_xlabel("perturbation direction (unit vector in state coordinates)")
    ax.set_ylabel("largest surviving |dx| (rad, rad/s)")
    ax.set_title(
        f"Survival for {study.config['n_steps']} steps at slope {study.config['slope']:g} rad "
        f"(passive walker: 0 in every direction)"
    )
    ax.axhline(study.config["max_magnitude"], color="0.6", lw=0.8, ls=":")
    ax.annotate(
        "largest magnitude tried",
        (x[-1] + 0.4, study.config["max_magnitude"]),
        fontsize=7,
        ha="right",
        va="bottom",
        color="0.4",
    )
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(axis="y", which="both", alpha=0.3)
    if study.passive_steps:
        steps = np.array(list(study.passive_steps.values()), dtype=float)
        mags = np.asarray(study.passive_magnitudes)
        bx.fill_between(
            mags,
            steps.min(axis=0),
            steps.max(axis=0),
            alpha=0.25,
            label=f"range over the {len(steps)} directions",
        )
        bx.plot(mags, np.median(steps, axis=0), marker="o", label="median")
        bx.legend(fontsize=8)
    bx.set_xscale("log")
    bx.set_xlabel("initial perturbation |dx| (rad, rad/s)")
    bx.set_ylabel("steps before falling")
    bx.set_title(
        "Passive walker (no control): steps walked from the gait plus a perturbation "
        f"(surviving needs {study.config['n_steps']})"
    )
    bx.grid(alpha=0.3)
    return _write(fig, path, dpi=110)


__all__ = ["plot_basin", "plot_bifurcation", "plot_robustness", "state_unit"]
