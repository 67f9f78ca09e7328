"""Fastest sustained walking on command in MuJoCo: forward, sideways and turning, and what limits each.

For each axis (:data:`AXES`) a ladder of commanded speeds is walked with
:func:`bipedlab.sim.command_walk.simulate_command_walk`: the command alone (the others zero) for
``duration`` seconds (10 s by default), then a stop. A trial is **sustained** when the robot neither
falls nor fails to come to rest standing after the stop. Its achieved speed is the mean velocity on
that axis over the steady part of the command (:class:`~bipedlab.sim.command_walk.Segment`). Each
trial that is not sustained is given the limit that ended it, from the last :data:`FAIL_WINDOW` of
its trace before the fall (or of the command, when it stopped but did not come to rest):

* *servo speed*: the share of ticks whose joint targets the controller slowed to the servos' speed;
* *servo torque*: the share of ticks with a leg servo at its torque limit;
* *ZMP margin*: the share of single-support ticks with the centre of pressure within :data:`EDGE`
  of the loaded sole's edge (tipping over it);
* *leg length*: the leg IK failed (a foot target out of reach) — it wins when it occurred;

whichever share is largest (ties: the order above); *ZMP margin* when none is hit (the DCM left the
feet: the step adjustment could not catch it). A walk that is sustained keeps the same shares over
its whole command, to show which limit it came closest to; when the fastest sustained walk fell
short of its command (below :data:`TRACKED` of it) its largest share is what the speed *levels off*
by (:meth:`CommandStudy.levels_off`). The ladder of an axis stops after
:data:`STOP_AFTER` trials in a row that are not sustained.

Results go to ``command_study_<robot>.json`` after every trial (atomically, :mod:`bipedlab._io`);
rerunning with the same settings skips the trials in the file; a file of other settings is refused,
not overwritten. The figure is ``command_study_<robot>.png``: achieved against commanded speed per
axis, sustained trials as dots and failures as crosses coloured by their limit.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from bipedlab._io import save_figure, write_json
from bipedlab.errors import ParameterError, check_range
from bipedlab.lipm.robots import Robot, get_robot
from bipedlab.sim.command_walk import constant_command, simulate_command_walk

AXES = ("forward", "sideways", "turning")
"""The study's axes: vx (m/s), vy (m/s), wz (rad/s)."""

UNITS = {"forward": "m/s", "sideways": "m/s", "turning": "rad/s"}

DEFAULT_LADDERS = {
    "forward": (0.1, 0.2, 0.3, 0.4, 0.5),
    "sideways": (0.025, 0.05, 0.075, 0.1, 0.15),
    "turning": (0.3, 0.6, 0.9, 1.2, 1.5),
}
"""Commanded speeds tried per axis (the OP3's range; for a larger robot pass ``ladders``)."""

LIMITS = ("servo speed", "servo torque", "ZMP margin", "leg length")

FAIL_WINDOW = 0.5
"""How far before a fall its cause is looked for, s."""

EDGE = 0.005
"""Distance from the sole's edge within which the CoP counts as at the edge, m."""

TRACKED = 0.85
"""A sustained trial that achieved less than this share of its command fell short of it."""

STOP_AFTER = 2
"""An axis's ladder stops after this many trials in a row that were not sustained."""

_FORMAT = "bipedlab command study v1"


@dataclass(frozen=True)
class CommandTrial:
    """One constant-command walk of the study.

    Attributes
    ----------
    axis : str
        One of :data:`AXES`.
    command : float
        Commanded speed on the axis, m/s or rad/s.
    sustained : bool
        Walked ``duration`` without falling and came to rest standing after the stop.
    achieved : float
        Mean velocity on the axis over the command's steady part, m/s or rad/s (NaN if none).
    tracking_error : float
        |achieved - commanded| / |commanded| on the axis (NaN if none).
    fall_time : float | None
        s since the first command.
    limit : str
        For a trial not sustained, one of :data:`LIMITS`; ``""`` otherwise.
    rate_limited, saturated, at_edge : float
        Shares of the ticks examined (see the module docstring) slowed to the servo speed, with a
        servo at its torque limit, with the CoP at the sole's edge (of single-support ticks).
    ik_failures : int
    steps, steps_adjusted : int
    """

    axis: str
    command: float
    sustained: bool
    achieved: float
    tracking_error: float
    fall_time: float | None
    limit: str
    rate_limited: float
    saturated: float
    at_edge: float
    ik_failures: int
    steps: int
    steps_adjusted: int


@dataclass(frozen=True)
class CommandStudy:
    """All trials of a study, and where they are.

    Attributes
    ----------
    robot : str
    duration : float
        s.
    trials : tuple[CommandTrial, ...]
    results_path, figure_path : Path
    """

    robot: str
    duration: float
    trials: tuple[CommandTrial, ...]
    results_path: Path
    figure_path: Path

    def fastest(self, axis: str) -> CommandTrial | None:
        """The sustained trial of ``axis`` with the largest achieved speed.

        Parameters
        ----------
        axis : str
            One of :data:`AXES`.

        Returns
        -------
        CommandTrial or None
            The sustained trial with the largest ``|achieved|`` (m/s or rad/s), or None when no trial of
            the axis was sustained.
        """
        ok = [
            t for t in self.trials if t.axis == axis and t.sustained and math.isfinite(t.achieved)
        ]
        return max(ok, key=lambda t: abs(t.achieved)) if ok else None

    def first_failure(self, axis: str) -> CommandTrial | None:
        """The trial of ``axis`` with the smallest commanded speed that was not sustained.

        Parameters
        ----------
        axis : str
            One of :data:`AXES`.

        Returns
        -------
        CommandTrial or None
            The failure with the smallest ``|command|``, whose limit is the axis's limit, or None when
            every trial was sustained.
        """
        bad = sorted((t for t in self.trials if t.axis == axis and not t.sustained), key=_key)
        return bad[0] if bad else None

    def levels_off(self, axis: str) -> tuple[str, float] | None:
        """What the axis's fastest sustained walk was closest to, when it fell short of its command.

        Parameters
        ----------
        axis : str
            One of :data:`AXES`.

        Returns
        -------
        tuple[str, float] or None
            The largest of the fastest sustained trial's shares (servo speed, servo torque, ZMP
            margin: see the module docstring) and its value (0 to 1), when that trial achieved
            less than :data:`TRACKED` of its command (the speed levels off below the command);
            None when it tracked its command or no trial was sustained.
        """
        best = self.fastest(axis)
        if best is None or abs(best.achieved) >= TRACKED * abs(best.command):
            return None
        shares = {
            "servo speed": best.rate_limited,
            "servo torque": best.saturated,
            "ZMP margin": best.at_edge,
        }
        name = max(shares, key=lambda k: shares[k])
        return name, shares[name]

    def summary(self) -> dict:
        """The study as plain JSON: per axis the fastest sustained speed and what limits it, and every trial.

        Returns
        -------
        dict
            ``robot``, ``duration`` (s), ``axes`` (for each axis with trials: ``unit``,
            ``fastest_sustained`` and ``at_command`` in that unit, ``first_failure_command`` and its
            ``limit``, ``levels_off`` [limit, share] of :meth:`levels_off`; None where there is
            none), ``trials`` (the :class:`CommandTrial` fields,
            non-finite floats as None), ``results`` and ``figure`` (paths as str).
        """
        axes = {}
        for axis in AXES:
            best, fail, off = self.fastest(axis), self.first_failure(axis), self.levels_off(axis)
            if best is None and fail is None:
                continue
            axes[axis] = {
                "unit": UNITS[axis],
                "fastest_sustained": None if best is None else best.achieved,
                "at_command": None if best is None else best.command,
                "first_failure_command": None if fail is None else fail.command,
                "limit": None if fail is None else fail.limit,
                "levels_off": None if off is None else list(off),
            }
        return {
            "robot": self.robot,
            "duration": self.duration,
            "axes": axes,
            "trials": [_clean(asdict(t)) for t in self.trials],
            "results": str(self.results_path),
            "figure": str(self.figure_path),
        }


def _key(t: CommandTrial) -> float:
    return abs(t.command)


def _clean(d: dict) -> dict:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()}


def classify(report, window: float = FAIL_WINDOW) -> tuple[str, float, float, float]:
    """The limit of a command walk's end, and the shares of ticks that hit each limit.

    The ticks examined are the last ``window`` seconds before the fall, or the whole commanded part
    (``t`` from 0 to the end of the first segment) when the robot did not fall. The limit follows the
    module docstring's rules: ``""`` for a sustained walk, ``"leg length"`` after any IK failure, else
    the largest share (ties: servo speed, servo torque, ZMP margin), ``"ZMP margin"`` when all are 0.

    Parameters
    ----------
    report : bipedlab.sim.command_walk.CommandWalkReport
        The walk, with its per-tick trace.
    window : float
        Length of the window before a fall, s.

    Returns
    -------
    limit, rate_limited, saturated, at_edge : str, float, float, float
        The limit (one of :data:`LIMITS`, or ``""``), and the shares (0 to 1) of the examined ticks
        whose joint targets were slowed to the servo speed, with a leg servo at its torque limit, and
        (of single-support ticks) with the CoP within :data:`EDGE` of the sole's edge; NaN when the
        trace is empty.
    """
    tr = report.trace
    t = tr["time"]
    if not len(t):
        return ("ZMP margin" if report.fell else ""), math.nan, math.nan, math.nan
    end = report.fall_time if report.fell else report.segments[0].end
    sel = (t >= end - window) & (t <= end) if report.fell else (t >= 0) & (t <= end)
    if not sel.any():
        sel = np.ones(len(t), dtype=bool)
    rate = float(np.mean(tr["rate_limited"][sel]))
    sat = float(np.mean(tr["saturated"][sel]))
    margin = tr["margin"][sel]
    single = np.isfinite(margin)
    edge = float(np.mean(margin[single] < EDGE)) if single.any() else 0.0
    if not report.fell and report.standing_at_end:
        return "", rate, sat, edge
    if report.ik_failures:
        return "leg length", rate, sat, edge
    shares = {"servo speed": rate, "servo torque": sat, "ZMP margin": edge}
    best = max(shares, key=lambda k: shares[k])
    return (best if shares[best] > 0 else "ZMP margin"), rate, sat, edge


def run_trial(robot: Robot, axis: str, command: float, duration: float, model=None) -> CommandTrial:
    """Walk one constant command on ``axis`` for ``duration`` s, then a stop, and classify it.

    Parameters
    ----------
    robot : Robot
        The robot.
    axis : str
        One of :data:`AXES`; the other two command components are zero.
    command : float
        Commanded speed on the axis: m/s (forward, sideways) or rad/s (turning); nonzero.
    duration : float
        How long the command lasts, s.
    model : SimModel or path-like, optional
        The MuJoCo model (default: the robot's).

    Returns
    -------
    CommandTrial
        Whether it was sustained, the achieved speed and relative tracking error, the limit (see
        :func:`classify`) and the step counts. A fall is an outcome, not an exception.
    """
    i = AXES.index(axis)
    cmd = [0.0, 0.0, 0.0]
    cmd[i] = float(command)
    report = simulate_command_walk(robot, constant_command(*cmd, duration), model)
    seg = report.segments[0]
    achieved = float(seg.mean_velocity[i])
    error = abs(achieved - command) / abs(command) if math.isfinite(achieved) else math.nan
    limit, rate, sat, edge = classify(report)
    return CommandTrial(
        axis=axis,
        command=float(command),
        sustained=(not report.fell) and report.standing_at_end,
        achieved=achieved,
        tracking_error=float(error),
        fall_time=report.fall_time,
        limit=limit,
        rate_limited=rate,
        saturated=sat,
        at_edge=edge,
        ik_failures=report.ik_failures,
        steps=report.steps,
        steps_adjusted=report.steps_adjusted,
    )


def command_limits(
    robot: Robot | str,
    out: str | os.PathLike,
    *,
    axes: Sequence[str] = AXES,
    ladders: dict[str, Sequence[float]] | None = None,
    duration: float = 10.0,
    model=None,
    progress: Callable[[int, int, str], None] | None = None,
) -> CommandStudy:
    """Run (or resume) the study of ``robot`` into the folder ``out``.

    Parameters
    ----------
    robot : Robot or str
    out : path-like
        Folder of ``command_study_<robot>.json`` and ``.png`` (created if absent).
    axes : sequence of str
        Some of :data:`AXES`.
    ladders : dict, optional
        Commanded speeds per axis (m/s, rad/s); default :data:`DEFAULT_LADDERS`.
    duration : float
        How long each command lasts, s.
    model : SimModel or path-like, optional
    progress : callable, optional
        ``progress(done, total, label)`` after each trial.

    Returns
    -------
    CommandStudy

    Raises
    ------
    ParameterError
        For an unknown axis, a bad duration, or a results file of other settings.
    """
    robot = get_robot(robot)
    check_range("duration", duration, 1.0, 600.0, unit="s")
    for a in axes:
        if a not in AXES:
            raise ParameterError("axes", a, "forward, sideways, turning")
    ladders = {
        a: tuple(map(float, (ladders or DEFAULT_LADDERS).get(a, DEFAULT_LADDERS[a]))) for a in axes
    }
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    results = folder / f"command_study_{robot.name}.json"
    figure = folder / f"command_study_{robot.name}.png"
    settings = {"robot": robot.name, "duration": float(duration)}
    done: dict[tuple[str, float], CommandTrial] = {}
    if results.exists():
        try:
            old = json.loads(results.read_text())
        except (OSError, ValueError):
            old = None
        if not isinstance(old, dict) or old.get("format") != _FORMAT:
            raise ParameterError("out", str(results), "a folder without another program's file")
        if old.get("settings") != settings:
            raise ParameterError(
                "out",
                str(results),
                f"a study of the same settings {settings} (or another folder)",
            )
        for rec in old.get("trials", []):
            rec = {k: (math.nan if v is None and k in _FLOATS else v) for k, v in rec.items()}
            trial = CommandTrial(**rec)
            done[(trial.axis, trial.command)] = trial
    total = sum(len(v) for v in ladders.values())
    count = 0
    for axis in axes:
        misses = 0
        for speed in ladders[axis]:
            count += 1
            trial = done.get((axis, speed))
            if trial is None and misses < STOP_AFTER:
                trial = run_trial(robot, axis, speed, duration, model)
                done[(axis, speed)] = trial
                _save(results, settings, done)
            if trial is not None:
                misses = 0 if trial.sustained else misses + 1
            if progress is not None:
                progress(count, total, f"{axis} {speed:g} {UNITS[axis]}")
    _save(results, settings, done)
    study = CommandStudy(robot.name, float(duration), tuple(done.values()), results, figure)
    plot_command_study(study, figure)
    return study


_FLOATS = ("achieved", "tracking_error", "rate_limited", "saturated", "at_edge")


def _save(path: Path, settings: dict, done: dict) -> None:
    write_json(
        path,
        {
            "format": _FORMAT,
            "settings": settings,
            "trials": [_clean(asdict(t)) for t in done.values()],
        },
    )


_COLOURS = {
    "servo speed": "tab:orange",
    "servo torque": "tab:red",
    "ZMP margin": "tab:purple",
    "leg length": "tab:brown",
}


def plot_command_study(study: CommandStudy, path: str | os.PathLike) -> Path:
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

    axes_present = [a for a in AXES if any(t.axis == a for t in study.trials)] or list(AXES)
    fig, axs = plt.subplots(1, len(axes_present), figsize=(4.2 * len(axes_present), 3.8))
    axs = np.atleast_1d(axs)
    for ax, axis in zip(axs, axes_present):
        trials = sorted((t for t in study.trials if t.axis == axis), key=_key)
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


__all__ = [
    "AXES",
    "CommandStudy",
    "CommandTrial",
    "DEFAULT_LADDERS",
    "classify",
    "command_limits",
    "plot_command_study",
    "run_trial",
]
