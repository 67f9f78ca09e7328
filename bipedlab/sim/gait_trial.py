"""One trial of a gait search (:mod:`bipedlab.sim.gait_search`): a walk on command in MuJoCo with a
profile, scored and checked against the constraints.

A trial (:func:`evaluate`) walks the objective's command (:func:`trial_commands`) held for
``duration`` s (default :data:`DEFAULT_DURATION`), then a stop, standing until at rest
(:func:`bipedlab.sim.simulate_command_walk`), with the trial's pushes (:func:`trial_pushes`). The
walk is deterministic (MuJoCo is, and nothing in the walk is random), so a trial's outcome is a
function of its profile: rerun it and the same numbers come out.

* **Objectives.** ``forward``, ``sideways``, ``turn``: a constant command at the profile's command
  limit on that axis (``walking.max_speed``; within
  :data:`~bipedlab.sim.command_walk.MAX_COMMAND`), or at ``command``; the *score* is the achieved
  mean velocity on the axis, along the command, over its steady part (m/s, m/s, rad/s;
  :class:`~bipedlab.sim.metrics.Segment`). ``sequence``: the command table
  :data:`~bipedlab.sim.command_walk.COMMAND_SEQUENCE` (its times scaled to ``duration`` when one
  is given); the score is its tracking, ``1 -`` the mean over the commanded rows of their tracking
  error (each at most 1): 1 tracks every row exactly.
* **Constraints** (:data:`VIOLATIONS`), measured in the same walk, each a violation >= 0 (0: met):
  *fall* (1 plus the share of the command not walked), *standing* (1 when the robot did not come
  to rest standing after the stop), *saturation* (the share of commanded ticks with a leg servo
  saturated beyond ``max_saturation``, default 0.2), *cop_margin* (how far the smallest CoP margin
  of single support falls below ``min_cop_margin``, default 0, in units of
  :data:`~bipedlab.sim.metrics.EDGE`), and *pushes* (the share of the pushes not survived:
  ``pushes`` lateral pushes of ``push_impulse`` N s, default 2 of 0.5 N s, alternately to the left
  and to the right, one every :data:`PUSH_SPACING` steps from step :data:`FIRST_PUSH_STEP`, at
  fixed gait phases spread over the step). A walk the controller refuses to start (a
  :class:`~bipedlab.errors.BipedlabError`) violates *fall* by 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from bipedlab.errors import BipedlabError, ParameterError, check_range
from bipedlab.lipm.profile import RobotProfile
from bipedlab.lipm.robots import Robot
from bipedlab.sim.command_walk import (
    COMMAND_SEQUENCE,
    MAX_COMMAND,
    CommandRow,
    constant_command,
    simulate_command_walk,
)
from bipedlab.sim.metrics import EDGE
from bipedlab.sim.push import TorsoPush

OBJECTIVES = ("forward", "sideways", "turn", "sequence")
"""What a study maximises (the module docstring)."""

UNITS = {"forward": "m/s", "sideways": "m/s", "turn": "rad/s", "sequence": ""}

DEFAULT_DURATION = 10.0
"""How long a trial's command is held, s."""

PUSH_IMPULSE = 0.5
"""A trial's pushes, N s."""

FIRST_PUSH_STEP = 4
"""The step during which the first push starts (the command has reached its speed by then)."""

PUSH_SPACING = 4
"""Steps between pushes (time to recover)."""

MAX_SATURATION = 0.2
"""Default largest share of commanded ticks with a leg servo saturated."""

VIOLATIONS = ("fall", "standing", "saturation", "cop_margin", "pushes")
"""The constraints (each trial's optuna constraints by these names)."""

__all__ = [
    "AXIS_KEYS",
    "DEFAULT_DURATION",
    "FIRST_PUSH_STEP",
    "MAX_SATURATION",
    "OBJECTIVES",
    "PUSH_IMPULSE",
    "PUSH_SPACING",
    "UNITS",
    "VIOLATIONS",
    "TrialOutcome",
    "check_command",
    "check_pushes",
    "evaluate",
    "score_scale",
    "trial_commands",
    "trial_pushes",
    "trial_score",
    "trial_violations",
]


@dataclass(frozen=True)
class TrialOutcome:
    """What one trial's walk measured.

    Attributes
    ----------
    score : float
        The objective's score (the module docstring), 0 where the walk gave none.
    violations : dict[str, float]
        Per constraint of :data:`VIOLATIONS`, >= 0 (0: met).
    fell : bool
    fall_time : float or None
        s since the first command.
    standing_at_end : bool
    saturated_fraction, min_cop_margin : float
        As :class:`~bipedlab.sim.metrics.CommandWalkReport` (share, m; NaN where unmeasured).
    pushes, pushes_survived : int
        Pushes planned and survived.
    ik_failures, steps : int
    error : str
        Why the walk did not run (``""`` when it did).
    """

    score: float
    violations: dict
    fell: bool
    fall_time: float | None
    standing_at_end: bool
    saturated_fraction: float
    min_cop_margin: float
    pushes: int
    pushes_survived: int
    ik_failures: int
    steps: int
    error: str = ""

    @property
    def violation(self) -> float:
        """The sum of the violations."""
        return float(sum(self.violations.values()))

    @property
    def feasible(self) -> bool:
        """Every constraint met."""
        return self.violation == 0.0

    def penalised(self, scale: float) -> float:
        """``score - scale x violation``: what CMA-ES maximises."""
        return self.score - scale * self.violation

    def to_json(self) -> dict:
        """The outcome as plain JSON (NaN as None)."""
        out = {
            k: getattr(self, k)
            for k in self.__dataclass_fields__
            if k != "violations"
        }
        out["violations"] = dict(self.violations)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in out.items()}



AXIS_KEYS = {"forward": "vx", "sideways": "vy", "turn": "wz"}


def check_command(objective: str, command: float | None) -> float | None:
    """``command`` checked for ``objective``: none for ``sequence``, else nonzero and within
    :data:`~bipedlab.sim.command_walk.MAX_COMMAND` on the axis."""
    if command is None:
        return None
    if objective == "sequence":
        raise ParameterError("command", command, "none with the sequence objective")
    limit = MAX_COMMAND[AXIS_KEYS[objective]]
    value = check_range("command", command, -limit, limit)
    if value == 0:
        raise ParameterError("command", command, f"a nonzero speed within +-{limit:g}")
    return value


def _axis_command(objective: str, profile: RobotProfile, command: float | None = None) -> float:
    """The constant command of ``objective``: ``command``, or the profile's limit on the axis,
    within :data:`~bipedlab.sim.command_walk.MAX_COMMAND`."""
    if command is not None:
        return check_command(objective, command)
    fwd, _, side, turn = profile.walking.max_speed
    return min({"forward": fwd, "sideways": side, "turn": turn}[objective], MAX_COMMAND[
        AXIS_KEYS[objective]])


def score_scale(objective: str, profile: RobotProfile, command: float | None = None) -> float:
    """The penalty's scale: the objective's command's size (m/s or rad/s), 1 for ``sequence``."""
    return 1.0 if objective == "sequence" else abs(_axis_command(objective, profile, command))


def trial_commands(
    objective: str,
    profile: RobotProfile,
    duration: float | None = None,
    command: float | None = None,
) -> list[CommandRow]:
    """A trial's command table.

    Parameters
    ----------
    objective : str
        One of :data:`OBJECTIVES`.
    profile : RobotProfile
        Its command limits (``walking.max_speed``).
    duration : float, optional
        s; default :data:`DEFAULT_DURATION`, and for ``sequence`` the table's own length.
    command : float, optional
        The constant command on the objective's axis (m/s or rad/s, nonzero; negative: backward,
        to the right, clockwise); default the profile's limit on it. Not for ``sequence``.

    Returns
    -------
    list[CommandRow]
        Ending with a stop.
    """
    if objective == "sequence":
        check_command(objective, command)
        rows = [CommandRow(*r) for r in COMMAND_SEQUENCE]
        if duration is None:
            return rows
        k = check_range("duration", duration, 0.0, 600.0, low_open=True, unit="s") / rows[-1].time
        return [CommandRow(r.time * k, r.vx, r.vy, r.wz) for r in rows]
    if objective not in OBJECTIVES:
        raise ParameterError("objective", objective, " or ".join(OBJECTIVES))
    cmd = [0.0, 0.0, 0.0]
    cmd[OBJECTIVES.index(objective)] = _axis_command(objective, profile, command)
    return constant_command(*cmd, DEFAULT_DURATION if duration is None else duration)


def trial_pushes(n: int, impulse: float = PUSH_IMPULSE) -> tuple[TorsoPush, ...]:
    """A trial's pushes: ``n`` lateral pushes of ``impulse`` N s, left and right in turn, during steps
    :data:`FIRST_PUSH_STEP` + :data:`PUSH_SPACING` k (the same stance foot each time), the pair k
    at phase ``(k + 0.5) / ceil(n / 2)`` of its step: at ``n = 2`` both mid-step, at ``n = 4`` a
    quarter and three quarters into it."""
    pairs = max(1, math.ceil(n / 2))
    return tuple(
        TorsoPush.at_phase(
            impulse if k % 2 == 0 else -impulse,
            FIRST_PUSH_STEP + PUSH_SPACING * k,
            (k // 2 + 0.5) / pairs,
        )
        for k in range(n)
    )


def check_pushes(pushes: int, rows: list[CommandRow], space, profile: RobotProfile) -> None:
    """Every push must fall within the command even at the slowest step the search tries."""
    if pushes == 0:
        return
    slowest = max(
        [p.high for p in space if p.name == "walking.step_time"] + [profile.walking.step_time]
    )
    steps = int(rows[-1].time / slowest)
    fit = max(0, (steps - 1 - FIRST_PUSH_STEP) // PUSH_SPACING + 1)
    if pushes > fit:
        raise ParameterError(
            "pushes",
            pushes,
            f"at most {fit} in a {rows[-1].time:g} s command (one every {PUSH_SPACING} steps "
            f"from step {FIRST_PUSH_STEP}; the slowest step searched lasts {slowest:.3f} s)",
        )


def trial_violations(
    report, rows, pushes: int, max_saturation: float = MAX_SATURATION, min_margin: float = 0.0
) -> dict[str, float]:
    """The violations of :data:`VIOLATIONS` (the module docstring) of a walk's report.

    Parameters
    ----------
    report : CommandWalkReport
    rows : list[CommandRow]
        Its command table (the last row's time is the command's end).
    pushes : int
        Pushes planned.
    max_saturation : float
    min_margin : float
        m.

    Returns
    -------
    dict[str, float]
        Each >= 0, 0 where met.
    """
    end = rows[-1].time
    if report.fell:
        walked = 0.0 if report.fall_time is None else min(max(report.fall_time / end, 0.0), 1.0)
        fall = 1.0 + (1.0 - walked)
    else:
        fall = 0.0
    sat = report.saturated_fraction
    margin = report.min_cop_margin
    return {
        "fall": fall,
        "standing": 1.0 if not report.fell and not report.standing_at_end else 0.0,
        "saturation": max(0.0, sat - max_saturation) if math.isfinite(sat) else 1.0,
        "cop_margin": max(0.0, min_margin - margin) / EDGE if math.isfinite(margin) else 1.0,
        "pushes": (pushes - min(report.pushes_survived, pushes)) / pushes if pushes else 0.0,
    }


def trial_score(objective: str, report) -> float:
    """The score of a walk's report (the module docstring); 0 where the walk measured none."""
    if objective == "sequence":
        errors = [s.tracking_error for s in report.segments if s.tracking_error is not None]
        errors = [min(e, 1.0) if math.isfinite(e) else 1.0 for e in errors]
        return 1.0 - sum(errors) / len(errors) if errors else 0.0
    axis = OBJECTIVES.index(objective)
    segment = report.segments[0]
    v = segment.mean_velocity[axis] * math.copysign(1.0, segment.command[axis])
    return float(v) if math.isfinite(v) else 0.0


def evaluate(
    robot: Robot | str,
    profile: RobotProfile,
    objective: str = "forward",
    *,
    duration: float | None = None,
    command: float | None = None,
    pushes: int = 2,
    push_impulse: float = PUSH_IMPULSE,
    max_saturation: float = MAX_SATURATION,
    min_cop_margin: float = 0.0,
    model=None,
) -> TrialOutcome:
    """One trial: walk ``profile`` on the objective's commands in MuJoCo and measure it (the module
    docstring).

    Parameters
    ----------
    robot : Robot or str
    profile : RobotProfile
    objective : str
        One of :data:`OBJECTIVES`.
    duration, command : float, optional
        s; m/s or rad/s (:func:`trial_commands`).
    pushes : int
    push_impulse : float
        N s.
    max_saturation : float
        Share of commanded ticks.
    min_cop_margin : float
        m.
    model : SimModel or path-like, optional

    Returns
    -------
    TrialOutcome
    """
    rows = trial_commands(objective, profile, duration, command)
    try:
        report = simulate_command_walk(
            robot, rows, model, profile, pushes=trial_pushes(pushes, push_impulse)
        )
    except BipedlabError as exc:  # the controller refused these values: an outcome, not a crash
        v = {k: 0.0 for k in VIOLATIONS}
        v["fall"] = 2.0
        return TrialOutcome(
            0.0, v, True, 0.0, False, math.nan, math.nan, pushes, 0, 0, 0,
            " ".join(str(exc).split())[:300],
        )
    return TrialOutcome(
        score=trial_score(objective, report),
        violations=trial_violations(report, rows, pushes, max_saturation, min_cop_margin),
        fell=report.fell,
        fall_time=report.fall_time,
        standing_at_end=report.standing_at_end,
        saturated_fraction=report.saturated_fraction,
        min_cop_margin=report.min_cop_margin,
        pushes=pushes,
        pushes_survived=min(report.pushes_survived, pushes),
        ik_failures=report.ik_failures,
        steps=report.steps,
    )


