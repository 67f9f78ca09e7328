"""Speed limits of a robot in MuJoCo: step length x single-support time, walked or fell, and why.

Every grid point is one short walk (:data:`STUDY_DISTANCE`) planned by each generator and played by
:func:`bipedlab.sim.simulate_walk`. A trial ends in one of three outcomes, and every failure gets the
limit that caused it:

* **unplannable**: the planner refuses the gait (a foot out of the leg's reach, a joint limit, a step
  beyond the robot's step limits): *leg length*;
* **fell**, classified from the last :data:`FAIL_WINDOW` before the fall by the share of it each
  limit was hit: *servo torque* (a leg servo at its torque limit) or *ZMP margin* (the centre of
  pressure within :data:`EDGE` of the loaded sole's edge: tipping over it), whichever is larger;
* **walked**: its margins are kept (peak servo torque, smallest CoP distance to the sole edge, largest
  leg extension) to show which limit it was closest to.

Results go to ``speed_study_<robot>[_feedback].json`` after every trial, written to a temporary file
and moved into place (:func:`bipedlab._io.write_json`), so an interrupted study loses at most the
trial in progress; rerunning it skips the trials already in the file. The figure is
``speed_study_<robot>[...].png``.
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from bipedlab._io import write_json
from bipedlab.errors import (
    BipedlabError,
    ParameterError,
    PlanError,
    UnreachableError,
    check_range,
)
from bipedlab.lipm.kinematics import LEFT, RIGHT, leg_points
from bipedlab.lipm.preview import GENERATORS, plan_with
from bipedlab.lipm.robots import Robot
from bipedlab.sim.playback import SATURATED, simulate_walk

STUDY_DISTANCE = 1.2
"""Length of each trial walk, m: long enough for several steady steps."""

FAIL_WINDOW = 0.5
"""How far before a fall its cause is looked for, s."""

EDGE = 0.005
"""Distance from the sole's edge within which the CoP counts as at the edge, m."""

MARGIN_PERCENTILE = 5.0
"""The CoP margin of a walk is this percentile of its per-tick margins (the minimum is a transient of
touch-down and lift-off)."""

SINGLE_CONTACT_SHARE = 0.02
"""A foot carrying less than this share of the load counts as off the ground (for the CoP margin)."""

LIMITS = ("servo torque", "leg length", "ZMP margin")
"""The limits a failure is attributed to."""

DEFAULT_GRIDS = {
    "op3": (np.round(np.arange(0.04, 0.1201, 0.02), 4), np.round(np.arange(0.20, 0.4501, 0.05), 4)),
    "af10": (
        np.round(np.arange(0.08, 0.2801, 0.04), 4),
        np.round(np.arange(0.22, 0.4601, 0.06), 4),
    ),
}
"""Default (step lengths m, single supports s) per robot."""

_FORMAT = "bipedlab speed study v1"


@dataclass(frozen=True)
class SpeedTrial:
    """One walk of the sweep.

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
        :data:`MARGIN_PERCENTILE` percentile of the distance of the measured CoP inside the loaded
        sole, m (see :func:`cop_margin`; 0: on the edge, tipping).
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
        """The trial's place in the grid: ``(generator, step_length, single_support)``, the last two
        rounded to 1e-6 (m, s) so a trial read back from JSON matches the grid point it was run at.
        """
        return _key(self.generator, self.step_length, self.single_support)


def _key(generator: str, step_length: float, single_support: float) -> tuple[str, float, float]:
    return generator, round(float(step_length), 6), round(float(single_support), 6)


@dataclass(frozen=True, eq=False)
class SpeedStudy:
    """The sweep's trials and where they were written.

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
        """The trials of one generator.

        Parameters
        ----------
        generator : str
            One of :attr:`generators`.

        Returns
        -------
        list of SpeedTrial
            In grid order (step length major); empty for a generator not in the study.
        """
        return [t for t in self.trials if t.generator == generator]

    def fastest(self, generator: str) -> SpeedTrial | None:
        """The fastest trial of ``generator`` that walked.

        Parameters
        ----------
        generator : str
            One of :attr:`generators`.

        Returns
        -------
        SpeedTrial or None
            The walked trial with the largest measured speed (m/s), or None when none walked.
        """
        walked = [t for t in self.of(generator) if t.outcome == "walked"]
        return max(walked, key=lambda t: t.speed) if walked else None

    def limit_counts(self, generator: str) -> str:
        """Failures of ``generator`` by cause, most frequent first, e.g. ``"servo torque 4, leg length 2"``.

        Parameters
        ----------
        generator : str
            One of :attr:`generators`.

        Returns
        -------
        str
            Each limit of :data:`LIMITS` that caused a failure with its count, or ``"none"``.
        """
        counts = Counter(t.limit for t in self.of(generator) if t.outcome != "walked")
        return ", ".join(f"{k} {v}" for k, v in counts.most_common()) or "none"

    def summary(self) -> dict:
        """The study as plain JSON: the grid, every trial, and the fastest walk per generator.

        Returns
        -------
        dict
            ``robot``, ``feedback``, ``generators``, ``step_lengths`` (m), ``single_supports`` (s),
            ``distance`` (m), ``fastest`` (generator to a trial row or None), ``trials`` (rows of
            :class:`SpeedTrial` fields, NaN as None), ``results`` and ``figure`` (paths as str).
        """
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


# ---------------------------------------------------------------------------------------------------
# Margins and causes
# ---------------------------------------------------------------------------------------------------


def leg_extension(pattern, robot: Robot) -> float:
    """Largest hip-to-ankle distance of the pattern over the leg length (1: a straight leg).

    Parameters
    ----------
    pattern : WalkPattern
        The planned walk; its joint angles are put through the leg's forward kinematics.
    robot : Robot
        The robot, for the kinematics and ``leg_length`` (thigh + shank, m).

    Returns
    -------
    float
        The ratio, dimensionless, over both legs and every sample.
    """
    worst = 0.0
    for side, cols in ((LEFT, slice(0, 6)), (RIGHT, slice(6, 12))):
        pts = leg_points(robot, side, pattern.joint_angles[:, cols])
        worst = max(worst, float(np.max(np.linalg.norm(pts[:, 1] - pts[:, 3], axis=1))))
    return worst / robot.leg_length


def cop_margin(trace, robot: Robot) -> np.ndarray:
    """Distance of the measured CoP inside the loaded sole's rectangle, per trace sample.

    Positive inside, negative outside; NaN unless one sole carries (nearly) all the load (the other
    below :data:`SINGLE_CONTACT_SHARE`): in double support the CoP may lie anywhere between the feet.

    Parameters
    ----------
    trace : bipedlab.sim.metrics.WalkTrace
        The measured walk: CoP, sole forces, ankle positions and headings.
    robot : Robot
        For the sole's size and its centre's offset from the ankle.

    Returns
    -------
    numpy.ndarray
        (n,) the margin, m: the smaller of the distances to the sole's front/back and side edges, in
        the sole's frame; for the sole the CoP is best inside.
    """
    force = np.nan_to_num(trace.foot_force)
    single = np.min(force, axis=1) < SINGLE_CONTACT_SHARE * np.sum(force, axis=1)
    rows = np.flatnonzero(single & np.isfinite(trace.cop[:, 0]))
    out = np.full(len(trace.time), np.nan)
    if not len(rows):
        return out
    best = np.full(len(rows), -np.inf)
    for side, index in ((LEFT, 0), (RIGHT, 1)):
        yaw = trace.feet_yaw[rows, index]
        d = trace.cop[rows] - trace.feet[rows, index, :2]
        c, s = np.cos(yaw), np.sin(yaw)
        local_x = c * d[:, 0] + s * d[:, 1] - robot.sole_center[0]
        local_y = -s * d[:, 0] + c * d[:, 1] - side * robot.sole_center[1]
        best = np.maximum(
            best,
            np.minimum(
                robot.foot_length / 2 - np.abs(local_x), robot.foot_width / 2 - np.abs(local_y)
            ),
        )
    out[rows] = best
    return out


def failure_cause(report, robot: Robot) -> str:
    """The limit behind a fall (see the module docstring).

    Over the last :data:`FAIL_WINDOW` s before the fall, the share of samples with a saturated servo
    is compared with the share with the CoP within :data:`EDGE` of the sole's edge; the larger names
    the cause (ties go to the servo torque).

    Parameters
    ----------
    report : bipedlab.sim.metrics.WalkReport
        The walk that fell.
    robot : Robot
        For the sole size.

    Returns
    -------
    str
        ``"servo torque"`` or ``"ZMP margin"``.
    """
    trace = report.trace
    window = trace.time >= (report.fall_time or trace.time[-1]) - FAIL_WINDOW
    saturated = float(np.mean(trace.torque_ratio[window] > SATURATED))
    margins = cop_margin(trace, robot)[window]
    measured = np.isfinite(margins)
    at_edge = float(np.mean(margins[measured] < EDGE)) if measured.any() else 0.0
    return "servo torque" if saturated >= at_edge else "ZMP margin"


def run_trial(
    robot: Robot,
    sim,
    generator: str,
    step_length: float,
    single_support: float,
    distance: float,
    feedback: bool,
) -> SpeedTrial:
    """Plan and simulate one grid point.

    Parameters
    ----------
    robot : Robot
        The robot, with the gait tuned for the simulator.
    sim : SimModel
        The MuJoCo model (from :func:`bipedlab.sim.models.load_sim_model`).
    generator : str
        Pattern generator, one of :data:`bipedlab.lipm.preview.GENERATORS`.
    step_length : float
        Step length, m.
    single_support : float
        Single-support time, s (the double support is the robot's gait's).
    distance : float
        Length of the walk, m.
    feedback : bool
        Run the stabilizer of :mod:`bipedlab.sim.feedback`.

    Returns
    -------
    SpeedTrial
        ``"walked"`` or ``"fell"`` with its cause and margins, or ``"unplannable"`` (limit
        ``"leg length"``, with the planner's message) when the planner refuses the gait: a refusal is
        an outcome, not an exception.
    """
    double = robot.gait.double_support
    nan = math.nan
    try:
        pattern = plan_with(
            generator,
            robot,
            step_length=step_length,
            single_support=single_support,
            distance=distance,
        )
    except (UnreachableError, PlanError, ParameterError) as exc:
        return SpeedTrial(
            generator,
            step_length,
            single_support,
            double,
            "unplannable",
            "leg length",
            nan,
            nan,
            nan,
            None,
            nan,
            nan,
            nan,
            nan,
            str(exc).splitlines()[0][:200],
        )
    report = simulate_walk(pattern, robot, sim, feedback=feedback)
    margins = cop_margin(report.trace, robot)
    walked = not report.fell
    return SpeedTrial(
        generator,
        step_length,
        single_support,
        double,
        "walked" if walked else "fell",
        "" if walked else failure_cause(report, robot),
        pattern.distance / report.duration,
        report.speed,
        report.distance,
        report.fall_time,
        report.max_torque_ratio,
        report.saturated_fraction,
        float(np.nanpercentile(margins, MARGIN_PERCENTILE)) if np.isfinite(margins).any() else nan,
        leg_extension(pattern, robot),
    )


# ---------------------------------------------------------------------------------------------------
# The sweep, resumable
# ---------------------------------------------------------------------------------------------------


def _row(trial: SpeedTrial) -> dict:
    """A trial as strict JSON (NaN as null)."""
    return {
        k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in asdict(trial).items()
    }


def _trial(row: dict) -> SpeedTrial:
    """Inverse of :func:`_row`."""
    return SpeedTrial(
        **{k: (math.nan if v is None and k != "fall_time" else v) for k, v in row.items()}
    )


def _load_trials(path: Path, robot: str, feedback: bool, distance: float) -> dict:
    """Trials already in ``path`` for the same robot, feedback and distance (others are redone)."""
    if not path.is_file():
        return {}
    try:
        payload = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return {}  # a torn file cannot happen (atomic writes); a foreign one is ignored
    same = (
        payload.get("format") == _FORMAT
        and payload.get("robot") == robot
        and payload.get("feedback") == feedback
        and payload.get("distance") == distance
    )
    if not same:
        return {}
    trials = {}
    for row in payload.get("trials", []):
        try:
            trial = _trial(row)
        except TypeError:
            continue
        trials[trial.key] = trial
    return trials


def speed_limits(
    robot: Robot | str,
    out: str | os.PathLike,
    *,
    generators: Sequence[str] = tuple(GENERATORS),
    feedback: bool = False,
    model=None,
    step_lengths: Sequence[float] | None = None,
    single_supports: Sequence[float] | None = None,
    distance: float | None = None,
    progress: Callable[[int, int, str], None] | None = None,
) -> SpeedStudy:
    """Sweep step length x single-support time for each generator; write results and a figure.

    Parameters
    ----------
    robot : Robot or str
        A name takes the gait tuned in MuJoCo (:func:`bipedlab.sim.tuning.sim_robot`) for the
        parameters the sweep does not vary.
    out : path-like
        Folder for ``speed_study_<robot>[_feedback].json`` and ``.png`` (created if needed).
    generators : sequence of str
        Pattern generators (``"lipm"``, ``"preview"``).
    feedback : bool
        Run the stabilizer in every walk.
    model : SimModel or path-like, optional
        The MuJoCo model (default: the robot's).
    step_lengths, single_supports : sequence of float, optional
        The grid, m and s (default :data:`DEFAULT_GRIDS`).
    distance : float, optional
        Walk length of each trial, m (default :data:`STUDY_DISTANCE`).
    progress : callable, optional
        ``progress(done, total, label)`` after each trial.

    Returns
    -------
    SpeedStudy
    """
    from bipedlab.sim.models import load_sim_model
    from bipedlab.sim.tuning import sim_robot

    robot = sim_robot(robot, feedback)
    for g in generators:
        if g not in GENERATORS:
            raise ParameterError("generator", g, " or ".join(GENERATORS))
    if not generators:
        raise ParameterError("generators", "", "at least one of " + ", ".join(GENERATORS))
    grid_l, grid_t = DEFAULT_GRIDS.get(robot.name, DEFAULT_GRIDS["op3"])
    lengths = np.asarray(grid_l if step_lengths is None else step_lengths, dtype=float).reshape(-1)
    supports = np.asarray(
        grid_t if single_supports is None else single_supports, dtype=float
    ).reshape(-1)
    for name, grid in (("step_lengths", lengths), ("single_supports", supports)):
        if grid.size == 0 or not np.all(np.isfinite(grid)) or np.any(grid <= 0):
            raise ParameterError(
                name,
                grid.tolist(),
                "at least one value, each finite and > 0 "
                f"({'m' if name == 'step_lengths' else 's'})",
            )
    distance = check_range(
        "distance",
        STUDY_DISTANCE if distance is None else distance,
        0.0,
        1000.0,
        low_open=True,
        unit="m",
    )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"speed_study_{robot.name}" + ("_feedback" if feedback else "")
    results_path, figure_path = out / f"{stem}.json", out / f"{stem}.png"
    sim = load_sim_model(robot, model) if not hasattr(model, "legs") else model
    done = _load_trials(results_path, robot.name, feedback, distance)
    grid = [(g, float(L), float(T)) for g in generators for T in supports for L in lengths]
    total = len(grid)

    def save() -> None:
        write_json(
            results_path,
            {
                "format": _FORMAT,
                "robot": robot.name,
                "feedback": feedback,
                "distance": distance,
                "trials": [_row(t) for t in done.values()],
            },
        )

    for i, (g, L, T) in enumerate(grid):
        if progress is not None:
            progress(i, total, f"{g}: step {L:.3f} m, T_s {T:.2f} s")
        key = _key(g, L, T)
        if key in done:
            continue
        try:
            done[key] = run_trial(robot, sim, g, L, T, distance, feedback)
        except BipedlabError as exc:  # anything else the planner refuses is still a data point
            done[key] = SpeedTrial(
                g,
                L,
                T,
                robot.gait.double_support,
                "unplannable",
                "leg length",
                math.nan,
                math.nan,
                math.nan,
                None,
                math.nan,
                math.nan,
                math.nan,
                math.nan,
                str(exc).splitlines()[0][:200],
            )
        save()
    if progress is not None:
        progress(total, total, "figure")
    save()
    study = SpeedStudy(
        robot.name,
        feedback,
        tuple(generators),
        lengths,
        supports,
        distance,
        tuple(done[_key(g, L, T)] for g, L, T in grid),
        results_path,
        figure_path,
    )
    from bipedlab.sim.study_figure import plot_speed_study

    plot_speed_study(study, figure_path)
    return study
