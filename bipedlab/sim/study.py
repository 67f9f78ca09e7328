"""How fast a robot walks in MuJoCo, and what limits it: two kinds of trials on one resumable runner.

**The runner** (:class:`StudyFile`). A study is a results file of trials, each under its key. The
file is rewritten after every trial (atomically, :mod:`bipedlab._io`), so an interrupted study loses
at most the trial in progress; rerunning it with the same settings skips the trials already there.
One rule for a file that is there already: it is resumed only when bipedlab wrote it for this study
(same format and settings); anything else is refused, never replaced.

**Planned trials** (:func:`speed_limits`: the grid step length x single-support time). Every grid
point is one short walk (:data:`STUDY_DISTANCE`) planned by each generator and played by
:func:`bipedlab.sim.simulate_walk`. Its outcome is *unplannable* (the planner refuses the gait: *leg
length*), *fell*, or *walked* (with its margins: peak servo torque, CoP margin, leg extension).

**Commanded trials** (:func:`command_limits`: per axis, forward, sideways, turning, a ladder of
constant commands held ``duration`` s, then a stop, walked by
:func:`bipedlab.sim.simulate_command_walk`). A trial is *sustained* when the robot neither falls nor
fails to come to rest standing after the stop; its achieved speed is the mean velocity on the axis
over the command's steady part. An axis's ladder stops after :data:`STOP_AFTER` trials in a row that
are not sustained.

**What limits a walk**, for both kinds, from :func:`bipedlab.sim.metrics.limit_shares` over the last
:data:`~bipedlab.sim.metrics.FAIL_WINDOW` before a fall (or the whole command): the shares of ticks
slowed to the servos' speed (*servo speed*), with a servo saturated (*servo torque*), with the CoP
at the sole's edge in single support (*ZMP margin*); the largest names the limit (ties: in that
order; *ZMP margin* when none is hit: the DCM left the feet), and *leg length* wins when the leg IK
failed. When the fastest sustained command walk fell short of its command (below :data:`TRACKED`)
its largest share is what its speed *levels off* by.

Files: ``speed_study_<robot>[_feedback].json`` / ``command_study_<robot>.json`` and a figure beside
each (:mod:`bipedlab.viz.study_plots`).
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from bipedlab._io import write_json
from bipedlab.errors import BipedlabError, ParameterError, check_range
from bipedlab.lipm.kinematics import LEFT, RIGHT, leg_points
from bipedlab.lipm.preview import GENERATORS, plan_with
from bipedlab.lipm.profile import RobotProfile, robot_profile
from bipedlab.lipm.robots import Robot, get_robot
from bipedlab.sim.command_walk import constant_command, simulate_command_walk
from bipedlab.sim.metrics import FAIL_WINDOW, cop_margin, limit_shares
from bipedlab.sim.models import SimModel, load_sim_model
from bipedlab.sim.playback import simulate_walk

STUDY_DISTANCE = 1.2
"""Length of each planned trial walk, m: long enough for several steady steps."""

MARGIN_PERCENTILE = 5.0
"""A walk's CoP margin is this percentile of its per-tick margins (the minimum is a transient of
touch-down and lift-off)."""

AXES = ("forward", "sideways", "turning")
"""The commanded study's axes: vx (m/s), vy (m/s), wz (rad/s)."""

UNITS = {"forward": "m/s", "sideways": "m/s", "turning": "rad/s"}

LADDER_SHARES = (0.2, 0.4, 0.6, 0.8, 1.0)
"""A commanded axis's ladder: these shares of the profile's command limit on the axis."""

TRACKED = 0.85
"""A sustained trial that achieved less than this share of its command fell short of it."""

STOP_AFTER = 2
"""An axis's ladder stops after this many trials in a row that were not sustained."""

LIMITS = ("servo speed", "servo torque", "ZMP margin", "leg length")
"""The limits a failure is attributed to."""

__all__ = [
    "AXES",
    "LIMITS",
    "STUDY_DISTANCE",
    "UNITS",
    "CommandStudy",
    "CommandTrial",
    "SpeedStudy",
    "SpeedTrial",
    "StudyFile",
    "command_limits",
    "default_grid",
    "default_ladders",
    "leg_extension",
    "limit_of",
    "run_commanded_trial",
    "run_planned_trial",
    "speed_limits",
]


# ---------------------------------------------------------------------------------------------
# The runner


class StudyFile:
    """A resumable results file: ``{"format", "settings", "trials": [row, ...]}``.

    Parameters
    ----------
    path : path-like
        The JSON file (its folder must exist).
    fmt : str
        The study's format tag.
    settings : dict
        What identifies the study (JSON values).
    key : callable
        ``key(row) -> hashable``: a trial's place in the study.

    Raises
    ------
    ParameterError
        (keyword ``out``) when ``path`` exists and is not this study's file.
    """

    def __init__(self, path: str | os.PathLike, fmt: str, settings: dict, key: Callable):
        self.path = Path(path)
        self.format, self.settings, self._key = fmt, json.loads(json.dumps(settings)), key
        self.rows: dict = {}
        if self.path.exists():
            try:
                old = json.loads(self.path.read_text())
            except (OSError, ValueError, UnicodeDecodeError):
                old = None
            if not isinstance(old, dict) or old.get("format") != fmt:
                raise ParameterError(
                    "out",
                    str(self.path),
                    "a folder without a file of that name that bipedlab did not write",
                    "it exists and is not a study of this kind: not overwritten",
                )
            if old.get("settings") != self.settings:
                raise ParameterError(
                    "out",
                    str(self.path),
                    f"a study of the same settings {self.settings} (or another folder)",
                    f"it holds a study of {old.get('settings')}: not overwritten",
                )
            for row in old.get("trials", []):
                self.rows[key(row)] = row

    def get(self, key):
        """The row stored under ``key``, or ``None``."""
        return self.rows.get(key)

    def record(self, row: dict) -> None:
        """Store ``row`` and rewrite the file (atomically)."""
        self.rows[self._key(row)] = row
        self.save()

    def save(self) -> None:
        """Write the file (atomically)."""
        write_json(
            self.path,
            {"format": self.format, "settings": self.settings, "trials": list(self.rows.values())},
        )


def _row(trial) -> dict:
    """A trial as strict JSON (NaN as null)."""
    return {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v)
        for k, v in asdict(trial).items()
    }


def _trial(cls, row: dict):
    """Inverse of :func:`_row` (null floats back to NaN)."""
    floats = {f.name for f in fields(cls) if f.type in ("float", float)}
    return cls(**{k: (math.nan if v is None and k in floats else v) for k, v in row.items()})


def limit_of(shares: dict[str, float], ik_failed: bool = False) -> str:
    """The limit a failure is attributed to (the module docstring's rule)."""
    if ik_failed:
        return "leg length"
    finite = {k: v for k, v in shares.items() if math.isfinite(v)}
    if not finite:
        return "ZMP margin"
    best = max(finite, key=lambda k: finite[k])
    return best if finite[best] > 0 else "ZMP margin"


def _profile(robot: Robot, profile: RobotProfile | None) -> RobotProfile:
    return profile if profile is not None else robot_profile(robot)


def _sim(robot: Robot, model) -> SimModel:
    return model if isinstance(model, SimModel) else load_sim_model(robot, model)


# ---------------------------------------------------------------------------------------------
# Planned trials


@dataclass(frozen=True)
class SpeedTrial:
    """One planned walk of the grid.

    Attributes
    ----------
    generator : str
    step_length, single_support, double_support : float
        m, s, s.
    outcome : str
        ``"walked"``, ``"fell"`` or ``"unplannable"``.
    limit : str
        For a failure, one of :data:`LIMITS`; ``""`` for a walk.
    planned_speed : float
        Planned path length / planned duration, m/s (NaN when unplannable).
    speed : float
        Measured distance / planned duration, m/s (NaN when unplannable).
    distance : float
        Measured distance, m.
    fall_time : float | None
        s.
    torque_ratio : float
        Peak ``|servo torque| / limit`` while walking.
    saturated_fraction : float
        Share of walking ticks with a saturated leg servo.
    cop_margin : float
        :data:`MARGIN_PERCENTILE` percentile of the CoP's distance inside the loaded sole, m.
    leg_extension : float
        Largest planned hip-to-ankle distance / (thigh + shank).
    note : str
        The planner's message for an unplannable trial.
    """

    generator: str
    step_length: float
    single_support: float
    double_support: float
    outcome: str
    limit: str
    planned_speed: float
    speed: float
    distance: float
    fall_time: float | None
    torque_ratio: float
    saturated_fraction: float
    cop_margin: float
    leg_extension: float
    note: str = ""

    @property
    def key(self) -> tuple[str, float, float]:
        """``(generator, step_length, single_support)``, the floats rounded to 1e-6."""
        return _planned_key(self.generator, self.step_length, self.single_support)


def _planned_key(generator: str, step_length: float, single_support: float):
    return generator, round(float(step_length), 6), round(float(single_support), 6)


def leg_extension(pattern, robot: Robot) -> float:
    """Largest hip-to-ankle distance of the pattern over the leg length (1: a straight leg).

    Parameters
    ----------
    pattern : WalkPattern
    robot : Robot

    Returns
    -------
    float
    """
    worst = 0.0
    for side, cols in ((LEFT, slice(0, 6)), (RIGHT, slice(6, 12))):
        pts = leg_points(robot, side, pattern.joint_angles[:, cols])
        worst = max(worst, float(np.max(np.linalg.norm(pts[:, 1] - pts[:, 3], axis=1))))
    return worst / robot.leg_length


def run_planned_trial(
    robot: Robot,
    sim: SimModel,
    generator: str,
    step_length: float,
    single_support: float,
    distance: float,
    feedback: bool,
    profile: RobotProfile | None = None,
) -> SpeedTrial:
    """Plan and simulate one grid point; a refusal of the planner is an outcome, not an exception.

    ``robot`` walks its profile's gait with the step length and single support changed (with
    ``feedback`` its footsteps walked by the walking controller, its timing the trial's).
    """
    from dataclasses import replace

    profile = _profile(robot, profile)
    gait = profile.gait
    robot = replace(robot, gait=gait)
    nan = math.nan
    try:
        pattern = plan_with(
            generator, robot, step_length=step_length, single_support=single_support,
            distance=distance,
        )
    except BipedlabError as exc:
        return SpeedTrial(
            generator, step_length, single_support, gait.double_support, "unplannable",
            "leg length", nan, nan, nan, None, nan, nan, nan, nan, str(exc).splitlines()[0][:200],
        )
    if feedback:  # the controller walks the trial's timing
        step = single_support + gait.double_support
        walking = replace(
            profile.walking, step_time=step, double_support=gait.double_support / step
        )
        profile = replace(profile, walking=walking)
    report = simulate_walk(pattern, robot, sim, feedback=feedback, profile=profile)
    trace = report.trace
    margins = cop_margin(trace, robot.foot_length, robot.foot_width, robot.sole_center)
    walked = not report.fell
    limit = ""
    if not walked:
        rows = trace.window(report.fall_time - FAIL_WINDOW, report.fall_time)
        limit = limit_of(limit_shares(trace, rows, margins))
    walking = margins[trace.time <= report.duration]
    finite = walking[np.isfinite(walking)]
    return SpeedTrial(
        generator,
        step_length,
        single_support,
        gait.double_support,
        "walked" if walked else "fell",
        limit,
        pattern.distance / report.duration,
        report.speed,
        report.distance,
        report.fall_time,
        report.max_torque_ratio,
        report.saturated_fraction,
        float(np.percentile(finite, MARGIN_PERCENTILE)) if len(finite) else nan,
        leg_extension(pattern, robot),
    )


@dataclass(frozen=True, eq=False)
class SpeedStudy:
    """The planned sweep's trials and where they were written.

    Attributes
    ----------
    robot : str
    feedback : bool
    generators : tuple[str, ...]
    step_lengths, single_supports : numpy.ndarray
        The grid, m and s.
    distance : float
        Length of each walk, m.
    trials : tuple[SpeedTrial, ...]
        The grid's trials (generator-major).
    results_path, figure_path : pathlib.Path
    """

    robot: str
    feedback: bool
    generators: tuple[str, ...]
    step_lengths: np.ndarray
    single_supports: np.ndarray
    distance: float
    trials: tuple[SpeedTrial, ...]
    results_path: Path
    figure_path: Path

    def of(self, generator: str) -> list[SpeedTrial]:
        """The trials of one generator, in grid order."""
        return [t for t in self.trials if t.generator == generator]

    def fastest(self, generator: str) -> SpeedTrial | None:
        """The walked trial of ``generator`` with the largest measured speed, or None."""
        walked = [t for t in self.of(generator) if t.outcome == "walked"]
        return max(walked, key=lambda t: t.speed) if walked else None

    def limit_counts(self, generator: str) -> str:
        """Failures of ``generator`` by cause, most frequent first (``"servo torque 4, ..."``)."""
        counts = Counter(t.limit for t in self.of(generator) if t.outcome != "walked")
        return ", ".join(f"{k} {v}" for k, v in counts.most_common()) or "none"

    def summary(self) -> dict:
        """The study as plain JSON: the grid, every trial, the fastest walk per generator."""
        return {
            "robot": self.robot,
            "feedback": self.feedback,
            "generators": list(self.generators),
            "step_lengths": self.step_lengths.tolist(),
            "single_supports": self.single_supports.tolist(),
            "distance": self.distance,
            "fastest": {g: (_row(b) if (b := self.fastest(g)) else None) for g in self.generators},
            "trials": [_row(t) for t in self.trials],
            "results": str(self.results_path),
            "figure": str(self.figure_path),
        }


def default_grid(gait) -> tuple[np.ndarray, np.ndarray]:
    """The planned study's grid around a gait: 5 step lengths from 0.5 to 1.5 times the gait's
    (to 5 mm), 6 single supports from 2/3 to 1.5 times its (to 10 ms)."""
    lengths = np.unique(np.round(np.linspace(0.5, 1.5, 5) * gait.step_length / 0.005) * 0.005)
    supports = np.unique(np.round(np.linspace(2 / 3, 1.5, 6) * gait.single_support, 2))
    return np.round(lengths, 4), np.round(supports, 4)


_PLANNED_FORMAT = "bipedlab speed study v2"


def speed_limits(
    robot: Robot | str,
    out: str | os.PathLike,
    *,
    generators: Sequence[str] = tuple(GENERATORS),
    feedback: bool = False,
    model=None,
    profile: RobotProfile | None = None,
    step_lengths: Sequence[float] | None = None,
    single_supports: Sequence[float] | None = None,
    distance: float | None = None,
    progress: Callable[[int, int, str], None] | None = None,
) -> SpeedStudy:
    """Sweep step length x single-support time for each generator; write results and a figure.

    Parameters
    ----------
    robot : Robot or str
    out : path-like
        Folder for ``speed_study_<robot>[_feedback].json`` and ``.png`` (created if needed).
    generators : sequence of str
        Pattern generators (``"lipm"``, ``"preview"``).
    feedback : bool
        Run the stabilizer in every walk.
    model : SimModel or path-like, optional
    profile : RobotProfile, optional
        Default :func:`bipedlab.lipm.profile.robot_profile`; the gait the sweep does not vary.
    step_lengths, single_supports : sequence of float, optional
        The grid, m and s (default :func:`default_grid` of the profile's gait).
    distance : float, optional
        Walk length of each trial, m (default :data:`STUDY_DISTANCE`).
    progress : callable, optional
        ``progress(done, total, label)`` before each trial.

    Returns
    -------
    SpeedStudy

    Raises
    ------
    ParameterError
        For an unknown generator, an empty or non-positive grid, a bad distance, or a results file
        that is not this study's.
    """
    robot = get_robot(robot)
    profile = _profile(robot, profile)
    if not generators:
        raise ParameterError("generators", "", "at least one of " + ", ".join(GENERATORS))
    for g in generators:
        if g not in GENERATORS:
            raise ParameterError("generator", g, " or ".join(GENERATORS))
    grid_l, grid_t = default_grid(profile.gait)
    lengths = np.asarray(grid_l if step_lengths is None else step_lengths, dtype=float).reshape(-1)
    supports = np.asarray(
        grid_t if single_supports is None else single_supports, dtype=float
    ).reshape(-1)
    for name, grid, unit in (("step_lengths", lengths, "m"), ("single_supports", supports, "s")):
        if grid.size == 0 or not np.all(np.isfinite(grid)) or np.any(grid <= 0):
            raise ParameterError(name, grid.tolist(), f"at least one value, each finite and > 0 ({unit})")
    distance = check_range(
        "distance", STUDY_DISTANCE if distance is None else distance, 0.0, 1000.0, low_open=True,
        unit="m",
    )
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    stem = f"speed_study_{robot.name}" + ("_feedback" if feedback else "")
    settings = {
        "robot": robot.name, "feedback": feedback, "distance": distance,
        "profile": _table(profile),
    }
    store = StudyFile(
        folder / f"{stem}.json", _PLANNED_FORMAT, settings,
        lambda r: _planned_key(r["generator"], r["step_length"], r["single_support"]),
    )
    sim = _sim(robot, model)
    grid = [(g, float(L), float(T)) for g in generators for T in supports for L in lengths]
    trials = []
    for i, (g, L, T) in enumerate(grid):
        if progress is not None:
            progress(i, len(grid), f"{g}: step {L:.3f} m, T_s {T:.2f} s")
        row = store.get(_planned_key(g, L, T))
        if row is None:
            row = _row(run_planned_trial(robot, sim, g, L, T, distance, feedback, profile))
            store.record(row)
        trials.append(_trial(SpeedTrial, row))
    if progress is not None:
        progress(len(grid), len(grid), "figure")
    store.save()
    study = SpeedStudy(
        robot.name, feedback, tuple(generators), lengths, supports, distance, tuple(trials),
        store.path, folder / f"{stem}.png",
    )
    from bipedlab.viz.study_plots import plot_speed_study

    plot_speed_study(study, study.figure_path)
    return study


def _table(profile: RobotProfile) -> dict:
    """The profile as JSON values (part of a study's settings: another profile is another study)."""
    return json.loads(json.dumps(profile.to_dict()))


# ---------------------------------------------------------------------------------------------
# Commanded trials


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
        Shares of the ticks examined (the module docstring) slowed to the servo speed, with a servo
        saturated, with the CoP at the sole's edge (of single-support ticks).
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


def run_commanded_trial(
    robot: Robot,
    axis: str,
    command: float,
    duration: float,
    model=None,
    profile: RobotProfile | None = None,
) -> CommandTrial:
    """Walk one constant command on ``axis`` for ``duration`` s, then a stop, and classify it.

    Parameters
    ----------
    robot : Robot
    axis : str
        One of :data:`AXES`; the other two command components are zero.
    command : float
        Commanded speed on the axis: m/s (forward, sideways) or rad/s (turning); nonzero.
    duration : float
        s.
    model : SimModel or path-like, optional
    profile : RobotProfile, optional

    Returns
    -------
    CommandTrial
    """
    i = AXES.index(axis)
    cmd = [0.0, 0.0, 0.0]
    cmd[i] = float(command)
    report = simulate_command_walk(
        robot, constant_command(*cmd, duration), _sim(robot, model), _profile(robot, profile)
    )
    achieved = float(report.segments[0].mean_velocity[i])
    error = abs(achieved - command) / abs(command) if math.isfinite(achieved) else math.nan
    sustained = (not report.fell) and report.standing_at_end
    shares = report.limits
    return CommandTrial(
        axis=axis,
        command=float(command),
        sustained=sustained,
        achieved=achieved,
        tracking_error=float(error),
        fall_time=report.fall_time,
        limit="" if sustained else limit_of(shares, report.ik_failures > 0),
        rate_limited=shares["servo speed"],
        saturated=shares["servo torque"],
        at_edge=shares["ZMP margin"],
        ik_failures=report.ik_failures,
        steps=report.steps,
        steps_adjusted=report.steps_adjusted,
    )


@dataclass(frozen=True)
class CommandStudy:
    """All trials of a commanded study, and where they are.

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

    AXES = AXES
    UNITS = UNITS

    def fastest(self, axis: str) -> CommandTrial | None:
        """The sustained trial of ``axis`` with the largest ``|achieved|``, or None."""
        ok = [t for t in self.trials if t.axis == axis and t.sustained and math.isfinite(t.achieved)]
        return max(ok, key=lambda t: abs(t.achieved)) if ok else None

    def first_failure(self, axis: str) -> CommandTrial | None:
        """The trial of ``axis`` with the smallest ``|command|`` that was not sustained, or None."""
        bad = sorted(
            (t for t in self.trials if t.axis == axis and not t.sustained),
            key=lambda t: abs(t.command),
        )
        return bad[0] if bad else None

    def levels_off(self, axis: str) -> tuple[str, float] | None:
        """What the axis's fastest sustained walk was closest to, when it fell short of its command:
        the largest of its shares (servo speed, servo torque, ZMP margin) and its value; None when
        it tracked its command (:data:`TRACKED`) or no trial was sustained."""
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
        """The study as plain JSON: per axis the fastest sustained speed and what limits it
        (``unit``, ``fastest_sustained``, ``at_command``, ``first_failure_command``, ``limit``,
        ``levels_off``), every trial, and the file paths."""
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
            "trials": [_row(t) for t in self.trials],
            "results": str(self.results_path),
            "figure": str(self.figure_path),
        }


def default_ladders(profile: RobotProfile) -> dict[str, tuple[float, ...]]:
    """Per axis :data:`LADDER_SHARES` of the profile's command limit (forward, sideways, turn)."""
    fwd, _, side, turn = profile.walking.max_speed
    return {
        axis: tuple(round(s * top, 3) for s in LADDER_SHARES)
        for axis, top in zip(AXES, (fwd, side, turn))
    }


_COMMANDED_FORMAT = "bipedlab command study v2"


def command_limits(
    robot: Robot | str,
    out: str | os.PathLike,
    *,
    axes: Sequence[str] = AXES,
    ladders: dict[str, Sequence[float]] | None = None,
    duration: float = 10.0,
    model=None,
    profile: RobotProfile | None = None,
    progress: Callable[[int, int, str], None] | None = None,
) -> CommandStudy:
    """Run (or resume) the commanded study of ``robot`` into the folder ``out``.

    Parameters
    ----------
    robot : Robot or str
    out : path-like
        Folder of ``command_study_<robot>.json`` and ``.png`` (created if absent).
    axes : sequence of str
        Some of :data:`AXES`.
    ladders : dict, optional
        Commanded speeds per axis (m/s, rad/s); default :func:`default_ladders`.
    duration : float
        How long each command lasts, s.
    model : SimModel or path-like, optional
    profile : RobotProfile, optional
    progress : callable, optional
        ``progress(done, total, label)`` after each trial.

    Returns
    -------
    CommandStudy

    Raises
    ------
    ParameterError
        For an unknown axis, a bad duration, or a results file that is not this study's.
    """
    robot = get_robot(robot)
    profile = _profile(robot, profile)
    check_range("duration", duration, 1.0, 600.0, unit="s")
    for a in axes:
        if a not in AXES:
            raise ParameterError("axes", a, "forward, sideways, turning")
    base = default_ladders(profile)
    ladders = {a: tuple(map(float, (ladders or base).get(a, base[a]))) for a in axes}
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    settings = {"robot": robot.name, "duration": float(duration), "profile": _table(profile)}
    store = StudyFile(
        folder / f"command_study_{robot.name}.json", _COMMANDED_FORMAT, settings,
        lambda r: (r["axis"], round(float(r["command"]), 9)),
    )
    sim = _sim(robot, model)
    total = sum(len(v) for v in ladders.values())
    count = 0
    trials = []
    for axis in axes:
        misses = 0
        for speed in ladders[axis]:
            count += 1
            row = store.get((axis, round(speed, 9)))
            if row is None and misses < STOP_AFTER:
                row = _row(run_commanded_trial(robot, axis, speed, duration, sim, profile))
                store.record(row)
            if row is not None:
                trial = _trial(CommandTrial, row)
                trials.append(trial)
                misses = 0 if trial.sustained else misses + 1
            if progress is not None:
                progress(count, total, f"{axis} {speed:g} {UNITS[axis]}")
    store.save()
    study = CommandStudy(
        robot.name, float(duration), tuple(trials), store.path,
        folder / f"command_study_{robot.name}.png",
    )
    from bipedlab.viz.study_plots import plot_command_study

    plot_command_study(study, study.figure_path)
    return study
