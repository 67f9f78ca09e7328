"""The figure of a gait search (:mod:`bipedlab.sim.gait_search`): :func:`plot_tuning`. Rendered off-screen
(Agg), written atomically."""

from __future__ import annotations

import math
import os
from pathlib import Path

from bipedlab._io import save_figure


def plot_tuning(result, path: str | os.PathLike) -> Path:
    """Draw a study in three panels and write it (format from the extension).

    Left: the score of every completed trial by trial number (discs: feasible; crosses: a constraint
    violated, coloured by the first one) and the best feasible score so far. Middle: score against
    the saturated share of commanded ticks, the Pareto front of the trials that meet every other
    constraint (:meth:`~bipedlab.sim.gait_search.TuneResult.pareto`) as a line, the saturation limit dashed.
    Right: the parameters' importance (PED-ANOVA), when the study has enough trials for it.

    Parameters
    ----------
    result : bipedlab.sim.gait_search.TuneResult
    path : path-like
        ``.png``, ``.svg`` or ``.pdf``.

    Returns
    -------
    Path
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    s = result.settings
    unit = result.unit
    names = result.constraints
    label = f"{s.objective} score" + (f", {unit}" if unit else " (tracking)")
    colours = dict(zip(names, ("tab:red", "tab:purple", "tab:orange", "tab:brown", "tab:pink")))
    done = result.completed
    fig, axes = plt.subplots(1, 3, figsize=(15.5, 4.6), constrained_layout=True)
    ax = axes[0]
    feasible = [t for t in done if t.outcome.feasible]
    if feasible:
        ax.scatter([t.number for t in feasible], [t.outcome.score for t in feasible], s=36,
                   color="tab:green", edgecolors="k", linewidths=0.5, label="feasible", zorder=3)
    for name in names:
        bad = [t for t in done if not t.outcome.feasible
               and next(k for k in names if t.outcome.violations[k] > 0) == name]
        if bad:
            ax.scatter([t.number for t in bad], [t.outcome.score for t in bad], marker="x", s=36,
                       color=colours[name], label=f"violates {name.replace('_', ' ')}", zorder=2)
    running, xs, ys = -math.inf, [], []
    for t in sorted(done, key=lambda t: t.number):
        if t.outcome.feasible and t.outcome.score > running:
            running = t.outcome.score
        if math.isfinite(running):
            xs.append(t.number)
            ys.append(running)
    if xs:
        ax.step(xs, ys, where="post", color="tab:green", lw=1.2, label="best feasible")
    base = result.baseline
    if base is not None:
        ax.axhline(base.outcome.score, color="0.5", lw=0.8, ls=":", label="the profile (trial 0)")
    ax.set_xlabel("trial")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel(label)
    ax.set_title(f"{s.robot}: {s.objective}, {len(done)} trials ({s.sampler})")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)

    ax = axes[1]
    front = result.pareto()
    on_front = {t.number for t in front}
    pts = [t for t in done if math.isfinite(t.outcome.saturated_fraction)]
    ax.scatter([t.outcome.saturated_fraction for t in pts], [t.outcome.score for t in pts],
               c=["tab:blue" if t.number in on_front else "0.7" for t in pts], s=30,
               edgecolors="k", linewidths=0.4, zorder=3)
    if front:
        ax.plot([t.outcome.saturated_fraction for t in front], [t.outcome.score for t in front],
                color="tab:blue", lw=1.2, label="Pareto front (every other constraint met)")
        for t in front:
            ax.annotate(str(t.number), (t.outcome.saturated_fraction, t.outcome.score),
                        fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.axvline(s.max_saturation, color="tab:red", ls="--", lw=1.0,
               label=f"saturation limit {s.max_saturation:g}")
    ax.set_xlabel("saturated share of commanded ticks")
    ax.set_ylabel(label)
    ax.set_title("score against servo saturation")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)

    ax = axes[2]
    if result.importance:
        labels = list(result.importance)[::-1]
        ax.barh(labels, [result.importance[n] for n in labels], color="tab:blue")
        ax.set_xlabel("importance (PED-ANOVA, sums to 1)")
        ax.tick_params(axis="y", labelsize=7)
    else:
        ax.text(0.5, 0.5, "too few trials for importances", ha="center", va="center",
                transform=ax.transAxes, color="0.4")
        ax.set_xticks([])
        ax.set_yticks([])
    ax.set_title("what the score depends on")
    return save_figure(fig, path)
