"""The figures of paper 000 (Figs. 2-7) and the gait families' eigenvalues, as PNG and SVG.

Every figure shows both gait families (long: blue, short: orange), axes labelled with units:

========================  ==================================================================
``fig2_stick_figure``     a step of each gait on the slope, snapshots from heel strike to heel strike
``fig3_joint_angles``     th1, th2, th3 vs time over two steps (the legs swap at heel strike)
``fig4_torso_phase``      torso phase portrait th3 vs dth3: the swing arc plus the impact jump
``fig5_step_length``      step length vs slope
``fig6_period``           step period vs slope
``fig7_cot_speed``        cost of transport vs walking speed
``fig_eigenvalues``       |lambda| of every nonzero eigenvalue vs slope, log scale, with |lambda| = 1
``fig_retraction``        swing-leg retraction angle vs slope (the 1 degree threshold dashed)
========================  ==================================================================

Figures 2-4 use each family's typical gait (its start point, at the model's reference slope, 0.05 rad
for the torso walker, the paper's typical gait); 5-7 and the eigenvalues use the whole families, with
the located bifurcations marked. matplotlib runs on the Agg backend: nothing opens a window.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from bipedlab._io import check_out_dir, save_figure
from bipedlab.errors import ParameterError
from bipedlab.passive.analysis import Family
from bipedlab.passive.dynamics import step_map
from bipedlab.passive.models.base import WalkerModel

COLORS = {"long": "tab:blue", "short": "tab:orange"}
MARKERS = {"fold": "s", "flip": "D", "neimark_sacker": "*", "branch_point": "P"}
FIGURES = (
    "fig2_stick_figure",
    "fig3_joint_angles",
    "fig4_torso_phase",
    "fig5_step_length",
    "fig6_period",
    "fig7_cot_speed",
    "fig_eigenvalues",
    "fig_retraction",
)


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _color(name: str, i: int) -> str:
    return COLORS.get(name, f"C{i + 2}")


def typical_gaits(families: dict[str, Family]) -> dict[str, tuple[np.ndarray, float]]:
    """Each family's start point ``(state, slope)``: the gait it was continued from.

    Parameters
    ----------
    families : dict of str to Family
        The continued gait families by name.

    Returns
    -------
    dict of str to (numpy.ndarray, float)
        For each family, the post-impact state (rad, rad/s) and slope (rad) of its point labelled
        ``"start"``, or of the point at its median arclength when none is.
    """
    out = {}
    for name, f in families.items():
        idx = [i for i, lab in enumerate(f.labels) if lab == "start"]
        i = idx[0] if idx else int(np.argmin(np.abs(f.arclength - np.median(f.arclength))))
        out[name] = (np.array(f.state[i]), float(f.slope[i]))
    return out


def _dense_step(model: WalkerModel, state: np.ndarray, slope: float):
    r = step_map(model, state, slope, dense=True)
    if r.fell:
        raise ParameterError(
            "state", list(state), f"a gait that completes a step (it fell: {r.reason})"
        )
    return r


# ------------------------------------------------------------------------------------------------
# Figs. 2-4: one step of each typical gait
# ------------------------------------------------------------------------------------------------
def plot_stick_figure(
    model: WalkerModel,
    gaits: dict[str, tuple[np.ndarray, float]],
    steps: int = 2,
    snapshots_per_step: int = 5,
):
    """Fig. 2: snapshots of ``steps`` steps of each gait on its slope.

    Drawn to scale in the world frame (x along the horizontal, y up, m); the stance foot moves to the
    landing point at each heel strike. Poses are evenly spaced in time, light to dark.

    Parameters
    ----------
    model : WalkerModel
        The walker.
    gaits : dict of str to (numpy.ndarray, float)
        Gait name (``"long"``, ``"short"``, ...) to its post-impact fixed-point state (rad, rad/s)
        and slope (rad), as from :func:`typical_gaits`; one panel (or curve) per gait.
    steps : int
        Steps shown per gait (the one periodic step, repeated).
    snapshots_per_step : int
        Poses drawn per step.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not saved; see :func:`save_formats`).

    Raises
    ------
    ParameterError
        When a gait's state falls before completing a step.
    """
    from bipedlab.viz.passive_animation import WalkerArtist, draw_slope, world_points

    plt = _plt()
    fig, axes = plt.subplots(1, len(gaits), figsize=(5.8 * len(gaits), 5.2), squeeze=False)
    for i, (name, (x, slope)) in enumerate(gaits.items()):
        ax = axes[0, i]
        r = _dense_step(model, x, slope)
        t, X = r.trajectory.t, r.trajectory.x
        d = model.swing_foot(r.x_minus)
        pts = []
        n = steps * snapshots_per_step
        for k in range(n + 1):
            step, frac = divmod(k, snapshots_per_step)
            if step == steps:
                step, frac = steps - 1, snapshots_per_step
            tk = r.time * frac / snapshots_per_step
            xk = np.array([np.interp(tk, t, X[:, j]) for j in range(model.n_x)])
            foot = step * d
            alpha = 0.2 + 0.8 * k / n
            WalkerArtist(ax, model, color=_color(name, i), alpha=alpha, mass_scale=9).update(
                xk, foot
            )
            pts.append(np.vstack(list(world_points(model, xk, foot).values())))
        allp = np.vstack(pts)
        lo, hi = allp.min(axis=0) - 0.1, allp.max(axis=0) + 0.1
        draw_slope(ax, slope, lo[0] - 0.2, hi[0] + 0.2)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1] - 0.1, hi[1])
        ax.set_aspect("equal")
        ax.set_xlabel("x along the horizontal (m)")
        ax.set_ylabel("height (m)")
        ax.set_title(
            f"{name} gait on a {slope:g} rad slope\nperiod {r.time:.3f} s, step {r.step_length:.3f} m, "
            f"a pose every {r.time / snapshots_per_step:.3f} s (light to dark)",
            fontsize=10,
        )
    fig.suptitle("Fig. 2  Sketch of the model walking")
    fig.tight_layout()
    return fig


def plot_joint_angles(
    model: WalkerModel, gaits: dict[str, tuple[np.ndarray, float]], steps: int = 2
):
    """Fig. 3: the model's angles against time over ``steps`` steps of each gait.

    Angles are the model's coordinates (rad, from the vertical); the legs swap roles at each heel
    strike, drawn as a dash-dotted line.

    Parameters
    ----------
    model : WalkerModel
        The walker.
    gaits : dict of str to (numpy.ndarray, float)
        Gait name (``"long"``, ``"short"``, ...) to its post-impact fixed-point state (rad, rad/s)
        and slope (rad), as from :func:`typical_gaits`; one panel (or curve) per gait.
    steps : int
        Steps shown per gait.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not saved; see :func:`save_formats`).

    Raises
    ------
    ParameterError
        When a gait's state falls before completing a step.
    """
    plt = _plt()
    fig, axes = plt.subplots(
        1, len(gaits), figsize=(5.5 * len(gaits), 4), squeeze=False, sharey=True
    )
    styles = ("-", "--", ":")
    for i, (name, (x, slope)) in enumerate(gaits.items()):
        ax = axes[0, i]
        r = _dense_step(model, x, slope)
        t, X = r.trajectory.t, r.trajectory.x
        for k in range(steps):
            for j, cname in enumerate(model.coordinate_names):
                ax.plot(
                    t + k * r.time,
                    X[:, j],
                    styles[j % 3],
                    color=f"C{j}",
                    label=cname if k == 0 else None,
                )
            ax.axvline((k + 1) * r.time, color="0.6", lw=0.8, ls="-.")
        ax.set_xlabel("time (s)")
        ax.set_title(f"{name} gait, slope {slope:g} rad (heel strikes dash-dotted)")
        ax.grid(alpha=0.3)
        ax.legend(loc="best")
    axes[0, 0].set_ylabel("angle from the vertical (rad)")
    fig.suptitle("Fig. 3  Joint angles vs time")
    fig.tight_layout()
    return fig


def plot_torso_phase(
    model: WalkerModel, gaits: dict[str, tuple[np.ndarray, float]], coordinate: int | None = None
):
    """Fig. 4: torso phase portrait (th3, dth3) over a step: the swing arc and the impact jump.

    A periodic gait's curve closes: the swing-phase arc from the post-impact state (dot) to the
    pre-impact state, then the heel-strike jump (dashed arrow) back to the start.

    Parameters
    ----------
    model : WalkerModel
        The walker.
    gaits : dict of str to (numpy.ndarray, float)
        Gait name (``"long"``, ``"short"``, ...) to its post-impact fixed-point state (rad, rad/s)
        and slope (rad), as from :func:`typical_gaits`; one panel (or curve) per gait.
    coordinate : int, optional
        Index of the coordinate to draw (default: ``th3`` if the model has it, else its last
        coordinate).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not saved; see :func:`save_formats`).

    Raises
    ------
    ParameterError
        When a gait's state falls before completing a step.
    """
    plt = _plt()
    j = (
        (model.coordinate_names.index("th3") if "th3" in model.coordinate_names else model.n_q - 1)
        if coordinate is None
        else coordinate
    )
    name_q = model.coordinate_names[j]
    fig, ax = plt.subplots(figsize=(6.5, 5))
    for i, (name, (x, slope)) in enumerate(gaits.items()):
        r = _dense_step(model, x, slope)
        X = r.trajectory.x
        c = _color(name, i)
        ax.plot(X[:, j], X[:, model.n_q + j], color=c, lw=2, label=f"{name} gait: swing phase")
        ax.annotate(
            "",
            xy=(r.x[j], r.x[model.n_q + j]),
            xytext=(r.x_minus[j], r.x_minus[model.n_q + j]),
            arrowprops=dict(arrowstyle="->", color=c, ls="--", lw=1.5),
        )
        ax.plot(
            [r.x_minus[j], r.x[j]],
            [r.x_minus[model.n_q + j], r.x[model.n_q + j]],
            "--",
            color=c,
            lw=1.2,
            label=f"{name} gait: heel-strike jump",
        )
        ax.plot([x[j]], [x[model.n_q + j]], "o", color=c, ms=6)
    ax.set_xlabel(f"{name_q} (rad)")
    ax.set_ylabel(f"d{name_q}/dt (rad/s)")
    ax.set_title("Fig. 4  Torso phase portrait over one step (closed: periodic)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------------------------
# Figs. 5-7 and the eigenvalues: the families
# ------------------------------------------------------------------------------------------------
def _upright(f: Family) -> np.ndarray:
    return np.asarray(f.upright, dtype=bool)


def _family_plot(
    families: dict[str, Family],
    key_x: str,
    key_y: str,
    xlabel: str,
    ylabel: str,
    title: str,
    scale_y: float = 1.0,
):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for i, (name, f) in enumerate(families.items()):
        m = _upright(f)
        c = _color(name, i)
        ax.plot(
            getattr(f, key_x)[m],
            getattr(f, key_y)[m] * scale_y,
            "-",
            color=c,
            lw=2,
            label=f"{name} gait",
        )
        for b in f.bifurcations:
            ax.plot(
                getattr(f, key_x)[b.index],
                getattr(f, key_y)[b.index] * scale_y,
                MARKERS.get(b.kind, "x"),
                color=c,
                mec="k",
                ms=7,
                label=f"{name}: {b.kind.replace('_', '-')} at {b.slope:.4f} rad",
            )
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def plot_step_length(families: dict[str, Family]):
    """Fig. 5: step length (m) against slope (rad).

    Parameters
    ----------
    families : dict of str to Family
        Gait family name (``"long"``, ``"short"``, ...) to its continued family; only upright points
        are drawn, bifurcations marked (fold: square, flip: diamond, Neimark-Sacker: star).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not saved; see :func:`save_formats`).
    """
    return _family_plot(
        families,
        "slope",
        "step_length",
        "slope (rad)",
        "step length (m)",
        "Fig. 5  Step length vs slope",
    )


def plot_period(families: dict[str, Family]):
    """Fig. 6: step period (s) against slope (rad).

    Parameters
    ----------
    families : dict of str to Family
        Gait family name (``"long"``, ``"short"``, ...) to its continued family; only upright points
        are drawn, bifurcations marked (fold: square, flip: diamond, Neimark-Sacker: star).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not saved; see :func:`save_formats`).
    """
    return _family_plot(
        families, "slope", "period", "slope (rad)", "step period (s)", "Fig. 6  Period vs slope"
    )


def plot_cot_speed(families: dict[str, Family]):
    """Fig. 7: cost of transport (dimensionless) against walking speed along the slope (m/s).

    For a passive gait the cost of transport is ``sin(slope)``: the potential energy lost per weight
    and distance walked.

    Parameters
    ----------
    families : dict of str to Family
        Gait family name (``"long"``, ``"short"``, ...) to its continued family; only upright points
        are drawn, bifurcations marked (fold: square, flip: diamond, Neimark-Sacker: star).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not saved; see :func:`save_formats`).
    """
    return _family_plot(
        families,
        "speed",
        "cost_of_transport",
        "walking speed along the slope (m/s)",
        "cost of transport (dimensionless)",
        "Fig. 7  Cost of transport vs speed",
    )


def plot_retraction(families: dict[str, Family]):
    """Swing-leg retraction angle before heel strike (deg) against slope (rad), 1 degree threshold dashed.

    Parameters
    ----------
    families : dict of str to Family
        Gait family name (``"long"``, ``"short"``, ...) to its continued family; only upright points
        are drawn, bifurcations marked (fold: square, flip: diamond, Neimark-Sacker: star).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not saved; see :func:`save_formats`).
    """
    from bipedlab.passive.analysis.orbits import RETRACTION_THRESHOLD

    fig = _family_plot(
        families,
        "slope",
        "retraction_angle",
        "slope (rad)",
        "swing-leg retraction (deg)",
        "Swing-leg retraction before heel strike",
        scale_y=180 / math.pi,
    )
    ax = fig.axes[0]
    ax.axhline(
        math.degrees(RETRACTION_THRESHOLD), color="0.4", ls="--", lw=1, label="1 degree threshold"
    )
    ax.legend(loc="best", fontsize=8)
    return fig


def plot_eigenvalues(families: dict[str, Family]):
    """``|lambda|`` of every nonzero eigenvalue of dS/dx against slope (log scale), with the unit circle.

    The largest modulus per family is drawn thick; the Poincare section's exact zero eigenvalue
    (moduli below 1e-6) is left out. Outside ``|lambda| = 1`` the gait is unstable.

    Parameters
    ----------
    families : dict of str to Family
        Gait family name (``"long"``, ``"short"``, ...) to its continued family; only upright points
        are drawn, bifurcations marked (fold: square, flip: diamond, Neimark-Sacker: star).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not saved; see :func:`save_formats`).
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9.5, 5))
    for i, (name, f) in enumerate(families.items()):
        m = _upright(f)
        c = _color(name, i)
        mod = np.abs(np.asarray(f.eigenvalues)[m])
        mod = -np.sort(-mod, axis=1)
        for k in range(mod.shape[1]):
            col = mod[:, k]
            if np.all(col < 1e-6):
                continue  # the section's exact zero (and finite-difference noise of other zeros)
            col = np.where(col < 1e-6, np.nan, col)
            ax.plot(
                f.slope[m],
                col,
                "-",
                color=c,
                lw=2.2 if k == 0 else 1.0,
                alpha=1.0 if k == 0 else 0.75,
                label=f"{name} gait" + (" (max |lambda|)" if k == 0 else "") if k <= 1 else None,
            )
        for b in f.bifurcations:
            ax.plot(
                [b.slope],
                [abs(b.critical)],
                MARKERS.get(b.kind, "x"),
                color=c,
                mec="k",
                ms=8,
                label=f"{name}: {b.kind.replace('_', '-')} at {b.slope:.4f} rad (lambda = "
                f"{b.critical.real:+.3f})",
            )
    ax.axhline(1.0, color="k", ls="--", lw=1.2, label="|lambda| = 1 (unit circle)")
    ax.set_yscale("log")
    ax.set_xlabel("slope (rad)")
    ax.set_ylabel("|eigenvalue| of dS/dx (dimensionless)")
    ax.set_title("Eigenvalues of the step-to-step map vs slope (outside 1: unstable)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0.0)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------------------------
# all of them
# ------------------------------------------------------------------------------------------------
def save_formats(
    fig, out_dir: Path, stem: str, formats: Sequence[str] = ("png", "svg"), dpi: int = 120
) -> list[Path]:
    """``fig`` as ``out_dir/stem.FMT`` for each format, each written atomically; then closes it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    out_dir : Path
        Existing folder to write into.
    stem : str
        File name without the extension.
    formats : sequence of str
        Extensions, e.g. ``("png", "svg")``.
    dpi : int
        Resolution of raster formats, dots per inch.

    Returns
    -------
    list of Path
        The files written, in the order of ``formats``.
    """
    paths = [save_figure(fig, out_dir / f"{stem}.{fmt}", dpi=dpi, close=False) for fmt in formats]
    _plt().close(fig)
    return paths


def make_figures(
    model: WalkerModel,
    out_dir: str | Path,
    families: dict[str, Family],
    *,
    typical: dict[str, tuple[np.ndarray, float]] | None = None,
    formats: Sequence[str] = ("png", "svg"),
    progress: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write every figure of :data:`FIGURES` for ``families`` to ``out_dir``.

    Parameters
    ----------
    model : WalkerModel
        The walker the families belong to.
    out_dir : str or Path
        Folder for the figures (created if missing).
    families : dict of str to Family
        The gait families by name; families whose kind is not ``"upright"`` are left out.
    typical : dict of str to (numpy.ndarray, float), optional
        The gaits of Figs. 2-4, name to (state, slope) (default: :func:`typical_gaits`).
    formats : sequence of str
        File formats, each of ``"png"``, ``"svg"``, ``"pdf"``.
    progress : callable, optional
        Called with each figure's stem before it is drawn.

    Returns
    -------
    list of Path
        The files written, figure by figure in :data:`FIGURES` order, each in every format.

    Raises
    ------
    ParameterError
        For an unwritable ``out_dir``, an unknown format, no upright family, or a typical gait that
        falls.
    """
    out = check_out_dir("out_dir", out_dir)
    for fmt in formats:
        if fmt not in ("png", "svg", "pdf"):
            raise ParameterError("formats", fmt, "png, svg or pdf")
    fams = {k: f for k, f in families.items() if f.kind == "upright"}
    if not fams:
        raise ParameterError("families", list(families), "at least one upright family")
    typical = typical_gaits(fams) if typical is None else typical
    makers = {
        "fig2_stick_figure": lambda: plot_stick_figure(model, typical),
        "fig3_joint_angles": lambda: plot_joint_angles(model, typical),
        "fig4_torso_phase": lambda: plot_torso_phase(model, typical),
        "fig5_step_length": lambda: plot_step_length(fams),
        "fig6_period": lambda: plot_period(fams),
        "fig7_cot_speed": lambda: plot_cot_speed(fams),
        "fig_eigenvalues": lambda: plot_eigenvalues(fams),
        "fig_retraction": lambda: plot_retraction(fams),
    }
    paths: list[Path] = []
    for stem in FIGURES:
        if progress is not None:
            progress(stem)
        paths += save_formats(makers[stem](), out, stem, formats)
    return paths


__all__ = [
    "FIGURES",
    "make_figures",
    "plot_stick_figure",
    "plot_joint_angles",
    "plot_torso_phase",
    "plot_step_length",
    "plot_period",
    "plot_cot_speed",
    "plot_eigenvalues",
    "plot_retraction",
    "typical_gaits",
]
