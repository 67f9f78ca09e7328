"""Figures of the kneed walker (the shipped spec ``specs/kneed.toml``): its gait and its family.

* :func:`plot_kneed_gait` — one step of a gait, to scale on its slope (thigh and shank drawn, a pose
  every fifth of the step) beside the knee angle ``th3 - th2`` and the leg angles over the step, the
  knee strike and heel strike marked;
* :func:`plot_kneed_family` — a family over slope: step length, period, the largest ``|eigenvalue|``
  of the step map (against the unit circle) and the cost of transport against ``sin(slope)`` (its
  value for any passive gait), with the located bifurcations (the fold where the long and short
  gaits meet) marked;
* :func:`make_kneed_figures` — both, plus the walking animation
  (:func:`~bipedlab.viz.passive_animation.animate_walk`), into one folder.

matplotlib runs on the Agg backend: nothing opens a window.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bipedlab._io import check_out_dir
from bipedlab.errors import ParameterError
from bipedlab.passive.analysis import Family, PeriodicOrbit
from bipedlab.passive.dynamics import step_map
from bipedlab.passive.models.base import WalkerModel
from bipedlab.viz.passive_plots import COLORS, MARKERS, save_formats


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _color(name: str, i: int) -> str:
    return COLORS.get(name, f"C{i + 2}")


def plot_kneed_gait(model: WalkerModel, gait: PeriodicOrbit, snapshots: int = 5):
    """One step of ``gait``: the stick figure on the slope and the angles over the step.

    Parameters
    ----------
    model : WalkerModel
        The kneed walker (coordinates ``th1, th2, th3``: stance leg, swing thigh, swing shank).
    gait : PeriodicOrbit
        A period-1 gait of ``model``.
    snapshots : int
        Poses drawn over the step (light to dark).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from bipedlab.viz.passive_animation import WalkerArtist, draw_slope, world_points

    r = step_map(model, gait.state, gait.slope, dense=True)
    if r.fell:
        raise ParameterError(
            "gait", gait.family, f"a gait that completes a step (fell: {r.reason})"
        )
    t, X = r.trajectory.t, r.trajectory.x
    events = dict(r.trajectory.events)
    plt = _plt()
    fig, (ax, ax2) = plt.subplots(
        1, 2, figsize=(12.5, 5.0), gridspec_kw={"width_ratios": [1.25, 1.0]}
    )
    pts = []
    for k in range(snapshots + 1):
        tk = r.time * k / snapshots
        xk = np.array([np.interp(tk, t, X[:, j]) for j in range(model.n_x)])
        WalkerArtist(ax, model, color="tab:blue", alpha=0.2 + 0.8 * k / snapshots).update(
            xk, np.zeros(2)
        )
        pts.append(np.vstack(list(world_points(model, xk, np.zeros(2)).values())))
    ks = events.get("knee_strike")
    if ks is not None:
        xk = np.array([np.interp(ks, t, X[:, j]) for j in range(model.n_x)])
        WalkerArtist(ax, model, color="tab:red", alpha=0.9).update(xk, np.zeros(2))
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0) - 0.1, allp.max(axis=0) + 0.1
    draw_slope(ax, gait.slope, lo[0] - 0.2, hi[0] + 0.2)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1] - 0.1, hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x along the horizontal (m)")
    ax.set_ylabel("height (m)")
    ax.set_title(
        f"{gait.family or 'a'} gait on a {gait.slope:g} rad slope: period {r.time:.3f} s, "
        f"step {r.step_length:.3f} m\na pose every {r.time / snapshots:.3f} s (light to dark), "
        "red: at knee strike",
        fontsize=10,
    )
    for j, (name, style) in enumerate(zip(model.coordinate_names, ("-", "--", ":"))):
        ax2.plot(t, X[:, j], style, color=f"C{j}", label=f"{name} (rad)")
    ax2.plot(t, X[:, 2] - X[:, 1], "-", color="k", lw=2, label="knee angle th3 - th2 (rad)")
    for name, te in r.trajectory.events:
        ax2.axvline(te, color="0.5", ls="-.", lw=1)
        ax2.text(te, ax2.get_ylim()[1], f" {name.replace('_', ' ')}", rotation=90, va="top")
    ax2.set_xlabel("time since heel strike (s)")
    ax2.set_ylabel("angle (rad)")
    ax2.grid(alpha=0.3)
    ax2.legend(loc="lower left", fontsize=8)
    ax2.set_title("angles over the step (knee free, then locked)", fontsize=10)
    fig.tight_layout()
    return fig


def plot_kneed_family(families: dict[str, Family]):
    """Step length, period, largest ``|eigenvalue|`` and cost of transport of ``families`` vs slope.

    Parameters
    ----------
    families : dict name -> Family
        Period-1 families of the kneed walker (e.g. from
        :func:`~bipedlab.passive.analysis.continue_family`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), sharex=True)
    panels = (
        ("step_length", "step length (m)", False),
        ("period", "step period (s)", False),
        ("max_abs_eigenvalue", "largest |eigenvalue| of dS/dx", True),
        ("cost_of_transport", "cost of transport (dimensionless)", False),
    )
    for ax, (key, label, log) in zip(axes.flat, panels):
        for i, (name, f) in enumerate(families.items()):
            c = _color(name, i)
            y = np.asarray(getattr(f, key))
            stable = np.asarray(f.stable, dtype=bool)
            ax.plot(f.slope, y, "-", color=c, lw=1.2, alpha=0.6)
            ax.plot(
                np.where(stable, f.slope, np.nan),
                np.where(stable, y, np.nan),
                "-",
                color=c,
                lw=3,
                label=f"{name} family (thick: stable)",
            )
            for b in f.bifurcations:
                ax.plot(
                    f.slope[b.index],
                    y[b.index],
                    MARKERS.get(b.kind, "x"),
                    color=c,
                    mec="k",
                    ms=7,
                    label=f"{b.kind.replace('_', '-')} at {b.slope:.4f} rad",
                )
        if key == "max_abs_eigenvalue":
            ax.axhline(1.0, color="k", ls="--", lw=1, label="|lambda| = 1")
        if key == "cost_of_transport":
            s = np.linspace(*ax.get_xlim(), 50)
            ax.plot(s, np.sin(s), ":", color="k", lw=1.5, label="sin(slope)")
        if log:
            ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, which="both")
        ax.legend(loc="best", fontsize=7)
    for ax in axes[1]:
        ax.set_xlabel("slope (rad)")
    fig.suptitle("Kneed walker (Hsu Chen 2007 parameters): the gait family over slope")
    fig.tight_layout()
    return fig


def make_kneed_figures(
    model: WalkerModel,
    gait: PeriodicOrbit,
    families: dict[str, Family],
    out_dir: str | Path,
    *,
    animation: bool = True,
    steps: int = 4,
) -> dict[str, Path]:
    """Write ``kneed_gait.png``, ``kneed_family.png`` and (``animation``) ``kneed_walk.gif`` to
    ``out_dir``.

    Parameters
    ----------
    model : WalkerModel
    gait : PeriodicOrbit
        The gait drawn and animated.
    families : dict name -> Family
    out_dir : str or Path
    animation : bool
        Also write the animation (periodic mode: the exact gait repeated, real time).
    steps : int
        Steps animated.

    Returns
    -------
    dict name -> Path
    """
    from bipedlab.viz.passive_animation import animate_walk

    out = check_out_dir("out_dir", out_dir)
    paths = {
        "gait": save_formats(plot_kneed_gait(model, gait), out, "kneed_gait", ("png",))[0],
        "family": save_formats(plot_kneed_family(families), out, "kneed_family", ("png",))[0],
    }
    if animation:
        paths["animation"] = animate_walk(
            model, gait.state, gait.slope, steps, out / "kneed_walk.gif", fps=25
        ).path
    return paths


__all__ = ["plot_kneed_gait", "plot_kneed_family", "make_kneed_figures"]
